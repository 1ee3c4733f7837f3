# A program built against the installed kcrawl through its CMake package (test_install.sh):
#   cmake -S tests/install -B B -DCMAKE_PREFIX_PATH=PREFIX && cmake --build B
cmake_minimum_required(VERSION 3.16)
project(kcrawl_consumer LANGUAGES C)
find_package(kcrawl 0.12 CONFIG REQUIRED)
add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE kcrawl::kcrawl)
