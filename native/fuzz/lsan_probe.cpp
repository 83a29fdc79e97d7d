// Leaks one allocation on purpose. Under AddressSanitizer with detect_leaks=1 it must exit non-zero with
// "LeakSanitizer: detected memory leaks"; anything else means leak checking does not work on this machine.
#include <cstdio>
#include <cstdlib>

void* volatile g_sink;

int main() {
    g_sink = std::malloc(64);
    g_sink = nullptr;  // the only pointer to the block is gone: a direct leak
    std::puts("lsan probe: leaked 64 bytes");
    return 0;
}
