// Test plugin: a shared library without the entry point.
extern "C" int some_other_function() { return 42; }
