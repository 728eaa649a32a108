// Linked beside the zmq tests: a header of wonder::zmq that defines a non-inline function or
// variable then fails to link (two definitions).
#include <wonder/zmq/transport.hpp>
