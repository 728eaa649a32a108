// A user's program: negotiate on the toy environment with the installed headers.
#include <cstdio>

#include <wonder/wonder.hpp>

int main() {
    const auto instance = wonder::reference::ToyInstance::random_chain(6, 4, 7);
    const wonder::reference::ToyEnvironment env(instance);
    const wonder::reference::OracleModel model(env);
    const wonder::reference::GreedyPolicy policy;
    const auto result = wonder::negotiate(env, model, policy, wonder::NegotiationParams{});
    std::printf("committed %zu of %zu agents\n", result.commits.size(), env.agent_count());
    return result.commits.empty() ? 1 : 0;
}
