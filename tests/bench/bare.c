/* bench_bare: a bare C program, the floor of bench_startup (a process that starts and exits:
 * the dynamic loader, libc only). */
int main(void)
{
    return 0;
}
