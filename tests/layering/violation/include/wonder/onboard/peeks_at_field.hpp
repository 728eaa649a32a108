// An on-board header that includes the radio field and the evaluator: the layering check must
// refuse both lines (tests/layering/CMakeLists.txt).
#include <wonder/physics/a2g_field.hpp>
#include <wonder/swarm/radio_environment.hpp>
