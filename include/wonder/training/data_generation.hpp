//! @file data_generation.hpp
//! @brief Stage-1 data: one episode of WONDER (oracle) on a scene, whose every negotiation round
//! labels what each UAV scored (labelling.hpp), as a SampleSet (sample_file.hpp).
//!
//! The episode is the evaluation protocol's (swarm/episode.hpp: flocking warm-up, then the
//! method), so the states are the synchronisation states a deployed swarm meets, and the
//! contexts are the commits of real negotiation rounds through the protocol: the empty context of
//! round 1, then what each UAV knew after each commit (within K_dep subgraph hops).
#ifndef WONDER_TRAINING_DATA_GENERATION_HPP
#define WONDER_TRAINING_DATA_GENERATION_HPP

#include <cstdint>
#include <string>
#include <utility>

#include <wonder/physics/scene.hpp>
#include <wonder/swarm/episode.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/swarm/radio_environment.hpp>
#include <wonder/training/labelling.hpp>
#include <wonder/training/sample_file.hpp>

namespace wonder::training {

//! Where a sample set comes from.
struct SampleSource {
    std::string split;             //!< train, validation or test
    std::uint64_t scene_seed = 0;  //!< the generated city's seed
    std::uint64_t episode_seed = 0;
    std::string fingerprint;  //!< harness::simulator_fingerprint of the configuration
};

//! Runs one labelling episode of WONDER (oracle) and returns its situations.
[[nodiscard]] inline SampleSet generate_samples(physics::Scene scene,
                                                const swarm::RadioEnvironmentParams& params,
                                                swarm::EpisodeConfig config,
                                                const swarm::MethodOptions& options,
                                                const SampleSource& source) {
    swarm::RadioEnvironment env(std::move(scene), params);
    LabelSink sink;
    LabellingOracleMethod method(options.negotiation, sink);
    config.seed = source.episode_seed;
    (void)swarm::run_episode(env, method, config, "wonder-oracle");
    SampleSet set;
    set.split = source.split;
    set.behaviour = "wonder-oracle";
    set.fingerprint = source.fingerprint;
    set.scene_seed = source.scene_seed;
    set.episode_seed = source.episode_seed;
    set.uavs = static_cast<std::uint32_t>(config.uavs);
    set.situations = std::move(sink.situations);
    return set;
}

//! Stage 3's fresh labels: one episode of the deployable learned method (world model `world`,
//! election `policy`) labelling what its own negotiations scored.
template <class Pol>
[[nodiscard]] SampleSet generate_fresh_samples(physics::Scene scene,
                                               const swarm::RadioEnvironmentParams& params,
                                               swarm::EpisodeConfig config,
                                               const onboard::PlannerOptions& options,
                                               const nn::JepaWorldModel& world,
                                               Pol policy,
                                               const SampleSource& source,
                                               std::string behaviour) {
    swarm::RadioEnvironment env(std::move(scene), params);
    LabelSink sink;
    LabellingLearnedMethod<Pol> method(world, std::move(policy), options, sink);
    config.seed = source.episode_seed;
    (void)swarm::run_episode(env, method, config, behaviour);
    SampleSet set;
    set.split = source.split;
    set.behaviour = std::move(behaviour);
    set.fingerprint = source.fingerprint;
    set.scene_seed = source.scene_seed;
    set.episode_seed = source.episode_seed;
    set.uavs = static_cast<std::uint32_t>(config.uavs);
    set.situations = std::move(sink.situations);
    return set;
}

}  // namespace wonder::training

#endif  // WONDER_TRAINING_DATA_GENERATION_HPP
