// The deployment boundary at compile time: nothing a deployable method is handed can evaluate a
// plan or hand out a radio field. The layering test (tests/layering) keeps onboard/ from
// including the headers that define them, and tests/harness/boundary_violation.cpp shows a
// method that tries to reach the evaluator failing to compile.
#include <doctest/doctest.h>

#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/onboard/static_map.hpp>
#include <wonder/onboard/uav_view.hpp>

using namespace wonder;
using namespace wonder::onboard;

namespace {

template <class T>
concept CanEvaluate = requires(T& t, const JointPlan& plan) { t.evaluate(plan); };
template <class T>
concept HasField = requires(T& t) { t.field(); };
template <class T>
concept HasMetrics = requires(T& t) { t.metrics(); };
template <class T>
concept HasPositions = requires(T& t) { t.positions(); };

}  // namespace

TEST_CASE("no on-board type can evaluate a plan or give out the radio field") {
    static_assert(!PlanEvaluator<OnboardEnvironment>);
    static_assert(!CanEvaluate<OnboardEnvironment> && !CanEvaluate<const OnboardEnvironment>);
    static_assert(!CanEvaluate<const UavView> && !CanEvaluate<const StaticMap>);
    static_assert(!HasField<const OnboardEnvironment> && !HasField<const UavView> &&
                  !HasField<const StaticMap>);
    static_assert(!HasMetrics<const OnboardEnvironment> && !HasMetrics<const StaticMap>);
    // The swarm's positions are not handed out either: each UAV has its view.
    static_assert(!HasPositions<const OnboardEnvironment>);
    CHECK(true);  // the checks above are static; reaching here means they compiled
}
