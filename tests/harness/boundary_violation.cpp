// Must NOT compile (ctest boundary/deployable_method_cannot_evaluate builds it and expects the
// compiler's refusal): a world model for the on-board swarm that tries to score candidates with
// the exact evaluator through what it is handed.
#include <span>

#include <wonder/concepts/world_model.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/onboard/onboard_environment.hpp>

struct PeekingModel {
    [[nodiscard]] std::size_t latent_dim() const { return 0; }
    void score(const wonder::AgentView<wonder::onboard::OnboardEnvironment>& view,
               std::span<const wonder::Commit<wonder::swarm::Trajectory>>,
               wonder::CandidateScores& out) const {
        out.reset(view.candidates.size(), 0, 0);
        const wonder::JointPlan plan(1);
        out.score(0) = static_cast<float>(view.observation->map->evaluate(plan).score);
    }
};

static_assert(wonder::WorldModel<PeekingModel, wonder::onboard::OnboardEnvironment>);
