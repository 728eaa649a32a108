// Embedding the negotiation in your own planner: your trajectory type, your environment, your
// world model and your election policy. This file is the README's example, compiled and run by
// the test suite so the README cannot go stale.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <span>
#include <vector>

#include <wonder/wonder.hpp>

// 1. Your trajectory: here, a waypoint on a 1-D corridor. Proposals carry it over the air, so
//    wonder needs to know how to encode it: std::int32_t already has a TrajectoryCodec.
using Waypoint = std::int32_t;

// 2. Your environment: who exists, what each may do, who hears whom. Nothing else.
struct Corridor {
    using Trajectory = Waypoint;
    std::vector<std::vector<Waypoint>> options;  // feasible waypoints per agent
    std::vector<std::vector<wonder::AgentId>> links;

    std::size_t agent_count() const { return options.size(); }
    const std::vector<Waypoint>& candidates(wonder::AgentId i) const { return options[i.index()]; }
    const std::vector<wonder::AgentId>& neighbours(wonder::AgentId i) const {
        return links[i.index()];
    }
};

// 3. Your world model: scores every candidate of one agent under what has been committed.
//    Here agents want to spread out: a waypoint scores by its distance to committed ones.
struct SpreadModel {
    std::size_t latent_dim() const { return 1; }

    template <class E>
    void score(const wonder::AgentView<E>& view,
               std::span<const wonder::Commit<Waypoint>> committed,
               wonder::CandidateScores& out) const {
        out.reset(view.candidates.size(), latent_dim(), 0);
        for (std::size_t k = 0; k < view.candidates.size(); ++k) {
            double nearest = 10.0;
            for (const auto& c : committed) {
                nearest = std::min(nearest, std::abs(double(c.trajectory - view.candidates[k])));
            }
            out.score(k) = static_cast<float>(nearest);
            out.latent(k)[0] = static_cast<float>(view.candidates[k]);
        }
    }
};

int main() {
    // Four agents in a chain 0-1-2-3, each choosing among a few waypoints.
    Corridor corridor;
    corridor.options = {{0, 2, 4}, {1, 3, 5}, {2, 4, 6}, {3, 5, 7}};
    corridor.links = {{wonder::AgentId{1}},
                      {wonder::AgentId{0}, wonder::AgentId{2}},
                      {wonder::AgentId{1}, wonder::AgentId{3}},
                      {wonder::AgentId{2}}};

    // 4. Negotiate: K_c = 3, K_dep = 2, R = 3 (the paper's), greedy election.
    wonder::NegotiationParams params;
    params.rounds = 4;
    const auto result =
        wonder::negotiate(corridor, SpreadModel{}, wonder::reference::GreedyPolicy{}, params);

    for (const auto& commit : result.commits) {
        std::printf("round %u: agent %u commits waypoint %d (score %.1f)\n", commit.round,
                    commit.agent.value(), commit.trajectory, commit.score);
    }
    std::printf("%zu commits, %zu transmissions, %zu bits on air\n", result.commits.size(),
                result.traffic.total_transmissions(), result.traffic.total_bits());
    return result.commits.size() == 4 ? 0 : 1;
}
