// Linked into every test executable beside the tests themselves: a header that defines a
// non-inline function or variable then fails to link (two definitions).
#include <wonder/wonder.hpp>
