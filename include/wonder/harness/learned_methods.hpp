//! @file learned_methods.hpp
//! @brief The deployable WONDER and its ablations (`tab:ablation_results`) as methods of the
//! episodes' registry, from model files:
//! | name | world model | election | rounds |
//! |---|---|---|---|
//! | `wonder` | JEPA after stage 3 (`wonder.wnn`) | PPO actor after stage 3 | R |
//! | `wonder-dr` | DR, no alignment loss (`wonder-dr.wnn`) | its PPO actor | R |
//! | `wonder-no-election` | as `wonder` | deterministic reduction (greedy, End when no score is positive) | R |
//! | `wonder-no-alternating` | stage 1 JEPA (`wonder-stage2.wnn`) | PPO actor after stage 2 | R |
//! | `wonder-r1` | as `wonder` | as `wonder` | 1 |
//! | `stacca-learned` | as `wonder` | none: each UAV its own best, all together | - |
//! | `mappo` | none: MAPPO's actor (`mappo.wnn`) | none: each UAV its most probable candidate | - |
//! | `magi` | none: MAGI's actor (`magi.wnn`) | none: one message exchange, then as `mappo` | - |
//! Every one is deployable: it runs an on-board planner through harness::DeployableMethod (the
//! WONDER rows onboard/planner.hpp behind the link guard; `stacca-learned`
//! onboard/parallel_planner.hpp, the baseline of issue 13, without a guard; `mappo`
//! onboard/mappo_planner.hpp, and `magi` onboard/magi_planner.hpp, also without one). A WONDER
//! model file is a bundle: the four JEPA networks, the election's networks when it was trained, and
//! metadata (fingerprint.hpp). A MAPPO file holds its actor, the centralised critic when training
//! left it there (the method does not load it), and metadata.
#ifndef WONDER_HARNESS_LEARNED_METHODS_HPP
#define WONDER_HARNESS_LEARNED_METHODS_HPP

#include <charconv>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <wonder/core/params.hpp>
#include <wonder/error.hpp>
#include <wonder/harness/deployable_method.hpp>
#include <wonder/harness/model_files.hpp>
#include <wonder/nn/election_actor.hpp>
#include <wonder/nn/jepa.hpp>
#include <wonder/nn/magi.hpp>
#include <wonder/nn/mappo_actor.hpp>
#include <wonder/nn/model_io.hpp>
#include <wonder/onboard/magi_planner.hpp>
#include <wonder/onboard/mappo_planner.hpp>
#include <wonder/onboard/parallel_planner.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/onboard/world_model.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/swarm/methods.hpp>

namespace wonder::harness {

//! What one model file holds.
struct LearnedBundle {
    std::shared_ptr<const nn::JepaWorldModel> world;
    std::shared_ptr<const nn::ElectionActor> election;  //!< null before stage 2
    nn::ModelMetadata metadata;
};

//! Whether a model file holds election networks.
[[nodiscard]] inline bool has_election(const std::vector<nn::NamedMlp>& networks) {
    for (const auto& n : networks) {
        if (n.name == "election.proposal") {
            return true;
        }
    }
    return false;
}

//! The metadata entry that says which election features a bundle's actor was trained on. Files
//! without it predate nn::election_score_unit (their actor saw raw scores) and are refused:
//! loaded, they would silently see every score a hundred times larger.
inline constexpr std::string_view election_features_key = "election features";
inline constexpr std::string_view election_features_value =
    "score/0.01, round/R, log1p(context), latent";

//! Reads a bundle; throws wonder::Error naming the file when it is not one.
[[nodiscard]] inline LearnedBundle load_bundle(const std::filesystem::path& path) {
    nn::ModelFile file = nn::load_model_file(path);
    LearnedBundle b;
    try {
        b.world = std::make_shared<const nn::JepaWorldModel>(
            nn::JepaWorldModel::from_networks(file.networks));
        if (has_election(file.networks)) {
            const auto it = file.metadata.find(std::string(election_features_key));
            if (it == file.metadata.end() || it->second != election_features_value) {
                wonder::detail::fail(
                    ErrorCode::parse_error, "its election was trained on other features (",
                    it == file.metadata.end() ? std::string("raw scores, an older build")
                                              : it->second,
                    "; this build: ", election_features_value, "); retrain it with wonder train");
            }
            b.election = std::make_shared<const nn::ElectionActor>(
                nn::ElectionActor::from_networks(file.networks));
        }
    } catch (const Error& e) {
        wonder::detail::fail(ErrorCode::parse_error, path.string(), ": ", e.what());
    }
    b.metadata = std::move(file.metadata);
    return b;
}

//! Writes a bundle.
inline void save_bundle(const std::filesystem::path& path,
                        const nn::JepaWorldModel& world,
                        const nn::ElectionActor* election,
                        const nn::ModelMetadata& metadata) {
    std::vector<nn::NamedMlp> nets = world.named_networks();
    nn::ModelMetadata meta = metadata;
    if (election != nullptr) {
        for (auto& n : election->named_networks()) {
            nets.push_back(std::move(n));
        }
        meta[std::string(election_features_key)] = std::string(election_features_value);
    }
    nn::save_models(path, nets, meta);
}

//! A learned WONDER method: the planner over a bundle's world model and an election.
template <class Pol>
class LearnedWonderMethod final : public swarm::Method {
public:
    using Planner = onboard::OnboardPlanner<onboard::LearnedWorldModel, Pol>;

    LearnedWonderMethod(LearnedBundle bundle, Pol policy, onboard::PlannerOptions options)
        : bundle_(std::move(bundle)),
          model_(*bundle_.world),
          method_(std::make_unique<Planner>(model_, std::move(policy), options)) {}

    LearnedWonderMethod(const LearnedWonderMethod&) = delete;
    LearnedWonderMethod& operator=(const LearnedWonderMethod&) = delete;

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        return method_.decide(env, ctx);
    }

    [[nodiscard]] const onboard::OnboardPlan& last_plan() const noexcept {
        return method_.last_plan();
    }

private:
    LearnedBundle bundle_;              // owns the networks the model points into
    onboard::LearnedWorldModel model_;  // the planner points to it: never moved
    DeployableMethod<Planner> method_;
};

//! `stacca-learned`: the deployable STACCA-style method (onboard/parallel_planner.hpp) over a
//! bundle's world model: each UAV's best trajectory against the hover base, all applied
//! together, no negotiation, no guard.
class LearnedParallelMethod final : public swarm::Method {
public:
    using Planner = onboard::ParallelPlanner<onboard::LearnedWorldModel>;

    explicit LearnedParallelMethod(LearnedBundle bundle)
        : bundle_(std::move(bundle)),
          model_(*bundle_.world),
          method_(std::make_unique<Planner>(model_)) {}

    LearnedParallelMethod(const LearnedParallelMethod&) = delete;
    LearnedParallelMethod& operator=(const LearnedParallelMethod&) = delete;

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        swarm::Decision d = method_.decide(env, ctx);
        d.stats.negotiated = false;  // each UAV decides alone
        return d;
    }

private:
    LearnedBundle bundle_;
    onboard::LearnedWorldModel model_;
    DeployableMethod<Planner> method_;
};

//! What a MAPPO model file holds: the actor the method runs, and the critic training keeps
//! beside it (null when the file has none, e.g. an actor exported alone).
struct MappoBundle {
    std::shared_ptr<const nn::MappoActor> actor;
    std::shared_ptr<const nn::MappoCritic> critic;
    nn::ModelMetadata metadata;
};

//! The metadata entry that says what a MAPPO actor's input is; a file with another (or none)
//! is refused rather than fed inputs it was not trained on. "mappo agents" records the swarm
//! size of the critic.
inline constexpr std::string_view mappo_features_key = "mappo features";
inline constexpr std::string_view mappo_features_value =
    "onboard deployment input (225), empty context";
inline constexpr std::string_view mappo_agents_key = "mappo agents";

namespace detail {
//! A MAPPO or MAGI model file read up to its policy: the networks and metadata, the input entry
//! checked (`features_key` must hold `features_value`), and the centralised critic under
//! `critic_name` when the file has one (its swarm size from `agents_key`). Shared by
//! load_mappo_bundle and load_magi_bundle; errors are parse_error and name what is wrong.
struct PolicyFile {
    nn::ModelFile file;
    std::shared_ptr<const nn::MappoCritic> critic;
};
[[nodiscard]] inline PolicyFile read_policy_file(nn::ModelFile file,
                                                 std::string_view what,
                                                 std::string_view features_key,
                                                 std::string_view features_value,
                                                 std::string_view agents_key,
                                                 const std::string& critic_name) {
    PolicyFile out{std::move(file), nullptr};
    const nn::ModelMetadata& meta = out.file.metadata;
    const auto it = meta.find(std::string(features_key));
    if (it == meta.end() || it->second != features_value) {
        wonder::detail::fail(
            ErrorCode::parse_error, "not a ", what, " model of this build's input (",
            it == meta.end() ? "no \"" + std::string(features_key) + "\"" : it->second,
            "; this build: ", features_value, ")");
    }
    bool has_critic = false;
    for (const auto& n : out.file.networks) {
        has_critic = has_critic || n.name == critic_name;
    }
    if (!has_critic) {
        return out;
    }
    const auto agents = meta.find(std::string(agents_key));
    if (agents == meta.end()) {
        wonder::detail::fail(ErrorCode::parse_error, "it has a critic but no \"", agents_key,
                             "\" entry");
    }
    // The whole entry must be one count of 1 to 100000: std::from_chars alone would take "4x"
    // as 4 and an empty entry would reach the critic as 0.
    const std::string& text = agents->second;
    std::size_t n = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
    if (ec != std::errc{} || end != text.data() + text.size() || n == 0 || n > 100000) {
        wonder::detail::fail(ErrorCode::parse_error, "\"", agents_key, "\" is \"", text,
                             "\" (need a swarm size of 1 to 100000)");
    }
    out.critic = std::make_shared<const nn::MappoCritic>(
        nn::MappoCritic::from_networks(out.file.networks, n, critic_name));
    return out;
}

//! Writes a MAPPO or MAGI file: the policy's networks `nets`, the critic when given (under
//! `critic_name`, its swarm size under `agents_key`), `metadata` and the input entry.
inline void write_policy_file(const std::filesystem::path& path,
                              std::vector<nn::NamedMlp> nets,
                              const nn::MappoCritic* critic,
                              const std::string& critic_name,
                              const nn::ModelMetadata& metadata,
                              std::string_view features_key,
                              std::string_view features_value,
                              std::string_view agents_key) {
    nn::ModelMetadata meta = metadata;
    meta[std::string(features_key)] = std::string(features_value);
    if (critic != nullptr) {
        for (auto& n : critic->named_networks(critic_name)) {
            nets.push_back(std::move(n));
        }
        meta[std::string(agents_key)] = std::to_string(critic->agents());
    }
    nn::save_models(path, nets, meta);
}
}  // namespace detail

//! Reads a MAPPO file; throws wonder::Error naming the file when it is not one.
[[nodiscard]] inline MappoBundle load_mappo_bundle(const std::filesystem::path& path) {
    nn::ModelFile file = nn::load_model_file(path);
    MappoBundle b;
    try {
        detail::PolicyFile f =
            detail::read_policy_file(std::move(file), "MAPPO", mappo_features_key,
                                     mappo_features_value, mappo_agents_key, "mappo.critic");
        b.actor =
            std::make_shared<const nn::MappoActor>(nn::MappoActor::from_networks(f.file.networks));
        if (b.actor->input_size() != onboard::deployment_input_size) {
            wonder::detail::fail(ErrorCode::parse_error, "its actor takes ", b.actor->input_size(),
                                 " features (need ", onboard::deployment_input_size, ")");
        }
        b.critic = std::move(f.critic);
        b.metadata = std::move(f.file.metadata);
    } catch (const Error& e) {
        wonder::detail::fail(ErrorCode::parse_error, path.string(), ": ", e.what());
    }
    return b;
}

//! Writes a MAPPO file: the actor, the critic when given, and `metadata` plus the entries
//! load_mappo_bundle checks.
inline void save_mappo_bundle(const std::filesystem::path& path,
                              const nn::MappoActor& actor,
                              const nn::MappoCritic* critic,
                              const nn::ModelMetadata& metadata) {
    detail::write_policy_file(path, actor.named_networks(), critic, "mappo.critic", metadata,
                              mappo_features_key, mappo_features_value, mappo_agents_key);
}

//! `mappo`: MAPPO's deployable policy (onboard/mappo_planner.hpp): each UAV its most probable
//! candidate by the shared actor from its own on-board input, all applied together; no
//! negotiation, no messages, no guard.
class LearnedMappoMethod final : public swarm::Method {
public:
    explicit LearnedMappoMethod(MappoBundle bundle)
        : bundle_(std::move(bundle)), method_(make_planner(bundle_)) {}

    LearnedMappoMethod(const LearnedMappoMethod&) = delete;
    LearnedMappoMethod& operator=(const LearnedMappoMethod&) = delete;

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        swarm::Decision d = method_.decide(env, ctx);
        d.stats.negotiated = false;  // each UAV decides alone
        return d;
    }

private:
    static std::unique_ptr<onboard::MappoPlanner> make_planner(const MappoBundle& b) {
        if (!b.actor) {
            wonder::detail::fail(ErrorCode::invalid_argument, "mappo needs a trained actor");
        }
        return std::make_unique<onboard::MappoPlanner>(*b.actor, false);
    }

    MappoBundle bundle_;  // owns the actor the planner points to
    DeployableMethod<onboard::MappoPlanner> method_;
};

//! What a MAGI model file holds: the actor (message encoder and scorer) the method runs, and
//! the centralised critic training keeps beside it (null when the file has none).
struct MagiBundle {
    std::shared_ptr<const nn::MagiActor> actor;
    std::shared_ptr<const nn::MappoCritic> critic;
    nn::ModelMetadata metadata;
};

//! The metadata entry that says what a MAGI actor's inputs are (refused when another);
//! "magi agents" records the swarm size of the critic.
inline constexpr std::string_view magi_features_key = "magi features";
inline constexpr std::string_view magi_features_value =
    "observation (160) to 64-float messages, one-hop mean and count; onboard deployment input "
    "(225), empty context";
inline constexpr std::string_view magi_agents_key = "magi agents";

//! Reads a MAGI file; throws wonder::Error naming the file when it is not one.
[[nodiscard]] inline MagiBundle load_magi_bundle(const std::filesystem::path& path) {
    nn::ModelFile file = nn::load_model_file(path);
    MagiBundle b;
    try {
        detail::PolicyFile f =
            detail::read_policy_file(std::move(file), "MAGI", magi_features_key,
                                     magi_features_value, magi_agents_key, "magi.critic");
        b.actor =
            std::make_shared<const nn::MagiActor>(nn::MagiActor::from_networks(f.file.networks));
        const nn::MagiShape& s = b.actor->shape();
        if (s.observation != onboard::observation_size ||
            s.features != onboard::deployment_input_size) {
            wonder::detail::fail(ErrorCode::parse_error, "its actor takes observations of ",
                                 s.observation, " and ", s.features, " candidate features (need ",
                                 onboard::observation_size, " and ", onboard::deployment_input_size,
                                 ")");
        }
        b.critic = std::move(f.critic);
        b.metadata = std::move(f.file.metadata);
    } catch (const Error& e) {
        wonder::detail::fail(ErrorCode::parse_error, path.string(), ": ", e.what());
    }
    return b;
}

//! Writes a MAGI file: the actor, the critic when given, and `metadata` plus the entries
//! load_magi_bundle checks.
inline void save_magi_bundle(const std::filesystem::path& path,
                             const nn::MagiActor& actor,
                             const nn::MappoCritic* critic,
                             const nn::ModelMetadata& metadata) {
    detail::write_policy_file(path, actor.named_networks(), critic, "magi.critic", metadata,
                              magi_features_key, magi_features_value, magi_agents_key);
}

//! `magi`: MAGI's deployable policy (onboard/magi_planner.hpp): each UAV sends its 64-float
//! message to its one-hop neighbours, then takes its most probable candidate from its own
//! on-board input and the mean of what it received; all applied together, no negotiation, no
//! guard. The messages' bits are the decision's bits on air.
class LearnedMagiMethod final : public swarm::Method {
public:
    explicit LearnedMagiMethod(MagiBundle bundle)
        : bundle_(std::move(bundle)), method_(make_planner(bundle_)) {}

    LearnedMagiMethod(const LearnedMagiMethod&) = delete;
    LearnedMagiMethod& operator=(const LearnedMagiMethod&) = delete;

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        swarm::Decision d = method_.decide(env, ctx);
        d.stats.negotiated = false;  // one message exchange, no negotiation
        return d;
    }

    [[nodiscard]] const onboard::MagiPlanner& planner() noexcept { return method_.planner(); }

private:
    static std::unique_ptr<onboard::MagiPlanner> make_planner(const MagiBundle& b) {
        if (!b.actor) {
            wonder::detail::fail(ErrorCode::invalid_argument, "magi needs a trained actor");
        }
        return std::make_unique<onboard::MagiPlanner>(*b.actor, false);
    }

    MagiBundle bundle_;  // owns the actor the planner points to
    DeployableMethod<onboard::MagiPlanner> method_;
};

//! The election of a bundle: its actor, greedy (the most probable action).
[[nodiscard]] inline nn::LearnedElection election_of(const LearnedBundle& b, const char* name) {
    if (!b.election) {
        wonder::detail::fail(ErrorCode::invalid_argument, name,
                             " needs a model file with a trained election (stage 2)");
    }
    return nn::LearnedElection{b.election.get(), false};
}

//! The model files of the learned methods, one member per ModelRole (model_files.hpp, which
//! names the methods each registers); a method is registered when its file is given.
struct LearnedModelFiles {
    std::optional<LearnedBundle> wonder;          //!< wonder, wonder-no-election, wonder-r1
    std::optional<LearnedBundle> stage2;          //!< wonder-no-alternating
    std::optional<LearnedBundle> direct_ranking;  //!< wonder-dr
    std::optional<MappoBundle> mappo;             //!< mappo
    std::optional<MagiBundle> magi;               //!< magi
};

//! Registers the methods of the table above whose model files are present; a file without
//! election networks (after stage 1 only) gives the methods that need none. The names are
//! harness::learned_method_files' (tests/harness/model_files.test.cpp checks it).
inline void add_learned_methods(swarm::MethodRegistry& registry, const LearnedModelFiles& files) {
    const auto add = [&registry](std::string name, std::string description, LearnedBundle b,
                                 bool learned_election, std::optional<std::size_t> rounds) {
        if (learned_election && !b.election) {
            return;  // a stage-1 file: only the methods without a learned election
        }
        registry.add(std::move(name), std::move(description),
                     [b, learned_election,
                      rounds](const swarm::MethodOptions& o) -> std::unique_ptr<swarm::Method> {
                         onboard::PlannerOptions options;
                         options.negotiation = o.negotiation;
                         options.link_faults = o.link_faults;
                         if (rounds) {
                             options.negotiation.rounds = *rounds;
                         }
                         if (learned_election) {
                             return std::make_unique<LearnedWonderMethod<nn::LearnedElection>>(
                                 b, nn::LearnedElection{b.election.get(), false}, options);
                         }
                         return std::make_unique<LearnedWonderMethod<reference::GreedyPolicy>>(
                             b, reference::GreedyPolicy{}, options);
                     });
    };
    if (files.wonder) {
        add("wonder", "WONDER: JEPA world model and PPO election, learned, deployable",
            *files.wonder, true, std::nullopt);
        add("wonder-no-election",
            "WONDER w/o election module: deterministic reduction (greedy) on the JEPA scores",
            *files.wonder, false, std::nullopt);
        add("wonder-r1", "WONDER w/o multi-round negotiation: R = 1", *files.wonder, true, 1);
        registry.add(
            "stacca-learned",
            "STACCA-style, learned: each UAV's best trajectory by the JEPA world model "
            "with the others hovering, all applied together; no negotiation, deployable",
            [b = *files.wonder](const swarm::MethodOptions&) -> std::unique_ptr<swarm::Method> {
                return std::make_unique<LearnedParallelMethod>(b);
            });
    }
    if (files.stage2) {
        add("wonder-no-alternating", "WONDER w/o alternating update: stage 1 and 2 only",
            *files.stage2, true, std::nullopt);
    }
    if (files.mappo) {
        registry.add(
            "mappo",
            "MAPPO: one shared policy, each UAV's most probable H-step trajectory from "
            "its own on-board input, all applied together; no messages, deployable",
            [b = *files.mappo](const swarm::MethodOptions&) -> std::unique_ptr<swarm::Method> {
                return std::make_unique<LearnedMappoMethod>(b);
            });
    }
    if (files.magi) {
        registry.add(
            "magi",
            "MAGI: MAPPO with one exchange of 64-float messages over the one-hop A2A links "
            "and a graph-information-bottleneck regulariser; each UAV's most probable H-step "
            "trajectory, all applied together; deployable",
            [b = *files.magi](const swarm::MethodOptions&) -> std::unique_ptr<swarm::Method> {
                return std::make_unique<LearnedMagiMethod>(b);
            });
    }
    if (files.direct_ranking) {
        add("wonder-dr", "WONDER w/o JEPA: the direct-ranking world model (no alignment loss)",
            *files.direct_ranking, true, std::nullopt);
    }
}

}  // namespace wonder::harness

#endif  // WONDER_HARNESS_LEARNED_METHODS_HPP
