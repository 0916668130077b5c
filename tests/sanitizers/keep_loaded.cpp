// Preloaded into the asan preset's tests (docs/reliability.md "Sanitizers"): dlclose keeps every library
// mapped. The Vulkan loader unloads the driver and the layers in vkDestroyInstance; LeakSanitizer reports
// at exit, when their addresses belong to no module any more, so a leak inside them would print as
// "<unknown module>" and no suppression (tests/sanitizers/lsan.supp names libraries) could match it.
// Built without sanitizers, so that uninstrumented programs of the suite (python3) can preload it too.
extern "C" int dlclose(void*) {
    return 0;
}
