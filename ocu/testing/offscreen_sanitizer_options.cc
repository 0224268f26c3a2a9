// Linked into the tests that run on Qt's offscreen platform. Qt 5.15's offscreen plugin never
// frees the QScreen it creates in the QApplication constructor (a plugin leak, not ours). Qt is
// built without frame pointers, so LeakSanitizer needs the slow unwinder to see that the
// allocation came from the plugin and match the suppression; everything else is still checked.

extern "C" {

// Read by AddressSanitizer before ASAN_OPTIONS, which can still override it.
const char* __asan_default_options() { return "fast_unwind_on_malloc=0"; }

// Added to the suppressions of LSAN_OPTIONS (tests/lsan.supp), not replacing them.
const char* __lsan_default_suppressions() { return "leak:libqoffscreen.so\n"; }

}  // extern "C"
