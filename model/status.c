#include "model/status.h"

const char *kc_strerror(int status)
{
    switch (status) {
#define KC_STATUS_CASE(name, code, text)                                                           \
    case name:                                                                                     \
        return text;
        KC_STATUS_TABLE(KC_STATUS_CASE)
#undef KC_STATUS_CASE
    }
    return "unknown status";
}
