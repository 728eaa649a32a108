// Linked into wonder_test_learn beside tests/odr.cpp: every learn header in a second translation
// unit, so a non-inline definition in one of them fails to link.
#include <wonder/learn/adam.hpp>
#include <wonder/learn/election_actor.hpp>
#include <wonder/learn/jepa.hpp>
#include <wonder/learn/losses.hpp>
#include <wonder/learn/mlp.hpp>
#include <wonder/learn/model_io.hpp>
