// Compile-time proof that the reference types model the concepts and that types missing one
// requirement do not. Building this file is the test.
#include <optional>
#include <span>
#include <vector>

#include <wonder/wonder.hpp>

namespace wonder::static_test {

using reference::GreedyPolicy;
using reference::OracleModel;
using reference::ToyCell;
using reference::ToyEnvironment;

static_assert(Environment<ToyEnvironment>);
static_assert(HoverEnvironment<ToyEnvironment>);
static_assert(!PartitionedEnvironment<ToyEnvironment>);
static_assert(!ObservingEnvironment<ToyEnvironment>);
static_assert(PlanEvaluator<const ToyEnvironment>);
static_assert(WorldModel<OracleModel<const ToyEnvironment>, ToyEnvironment>);
static_assert(Policy<GreedyPolicy, ToyCell>);
static_assert(Transport<InMemoryTransport>);
static_assert(Observer<NullObserver, ToyCell>);
static_assert(Observer<RecordingObserver<ToyCell>, ToyCell>);

// A minimal environment, then one type per missing requirement.
struct Minimal {
    using Trajectory = int;
    std::size_t agent_count() const { return 0; }
    std::span<const int> candidates(AgentId) const { return {}; }
    std::span<const AgentId> neighbours(AgentId) const { return {}; }
};
static_assert(Environment<Minimal>);

struct NoTrajectory {
    std::size_t agent_count() const { return 0; }
    std::span<const int> candidates(AgentId) const { return {}; }
    std::span<const AgentId> neighbours(AgentId) const { return {}; }
};
static_assert(!Environment<NoTrajectory>);

struct UnencodableTrajectory : Minimal {
    struct Opaque {};
    using Trajectory = Opaque;
    std::span<const Opaque> candidates(AgentId) const { return {}; }
};
static_assert(!Environment<UnencodableTrajectory>);

struct ListNeighbours : Minimal {
    std::vector<int> neighbours(AgentId) const { return {}; }  // ints, not AgentIds
};
static_assert(!Environment<ListNeighbours>);

struct NoCount {
    using Trajectory = int;
    std::span<const int> candidates(AgentId) const { return {}; }
    std::span<const AgentId> neighbours(AgentId) const { return {}; }
};
static_assert(!Environment<NoCount>);

struct WithObservation : Minimal {
    struct Observation {
        float x = 0;
    };
    Observation observe(AgentId) const { return {}; }
};
static_assert(ObservingEnvironment<WithObservation>);
static_assert(std::is_same_v<observation_t<WithObservation>, WithObservation::Observation>);

struct EvaluatorWithoutCount {
    PlanValue evaluate(const JointPlan&) const { return {}; }
};
static_assert(!PlanEvaluator<EvaluatorWithoutCount>);

struct ModelWithoutLatent {
    template <class E>
    void score(const AgentView<E>&,
               std::span<const Commit<trajectory_t<E>>>,
               CandidateScores&) const {}
};
static_assert(!WorldModel<ModelWithoutLatent, Minimal>);

struct MutatingModel {
    std::size_t latent_dim() const { return 0; }
    template <class E>
    void score(const AgentView<E>&, std::span<const Commit<trajectory_t<E>>>, CandidateScores&) {}
};
// Not const: a model must be a pure function of what the agent knows.
static_assert(!WorldModel<MutatingModel, Minimal>);

struct PolicyReturningIndex {
    template <class T>
    std::size_t elect(std::span<const Proposal<T>>,
                      std::span<const Commit<T>>,
                      const ElectionInfo&) const {
        return 0;
    }
};
static_assert(!Policy<PolicyReturningIndex, int>);

struct SendOnlyTransport {
    void send(AgentId, std::span<const AgentId>, std::span<const std::byte>, std::size_t) {}
};
static_assert(!Transport<SendOnlyTransport>);

}  // namespace wonder::static_test
