//! @file wonder.hpp
//! @brief Umbrella header: the core (concepts, negotiation protocol, reference models,
//! diagnostics). Never includes radio/ or learn/, which need their own components.
#ifndef WONDER_WONDER_HPP
#define WONDER_WONDER_HPP

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/observer.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/concepts/policy.hpp>
#include <wonder/concepts/transport.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/config.hpp>
#include <wonder/core/bits.hpp>
#include <wonder/core/file_read.hpp>
#include <wonder/core/graph.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/ordering.hpp>
#include <wonder/core/params.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/core/proposal_buffer.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/core/trajectory_codec.hpp>
#include <wonder/diagnostics/composition_gap.hpp>
#include <wonder/diagnostics/counterfactual.hpp>
#include <wonder/diagnostics/payload.hpp>
#include <wonder/diagnostics/recall.hpp>
#include <wonder/diagnostics/sequential.hpp>
#include <wonder/error.hpp>
#include <wonder/negotiation/agent.hpp>
#include <wonder/negotiation/codec.hpp>
#include <wonder/negotiation/commit_safety.hpp>
#include <wonder/negotiation/faulty_transport.hpp>
#include <wonder/negotiation/local_view.hpp>
#include <wonder/negotiation/memory_transport.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/negotiation/outcome.hpp>
#include <wonder/negotiation/partition.hpp>
#include <wonder/negotiation/sync_driver.hpp>
#include <wonder/reference/centralised.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/oracle_model.hpp>
#include <wonder/reference/synthetic_environment.hpp>
#include <wonder/reference/toy_environment.hpp>
#include <wonder/version.hpp>

#endif  // WONDER_WONDER_HPP
