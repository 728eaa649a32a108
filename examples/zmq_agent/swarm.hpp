// What every agent process of examples/zmq_agent agrees on without talking: the swarm built from
// a seed (the same environment, world model, policy and partition in every process), the
// report line an agent prints at the end, and a digest of the packets it heard. The tests
// (tests/zmq) include this file to build the same swarm in memory and to read the reports.
#ifndef WONDER_EXAMPLES_ZMQ_AGENT_SWARM_HPP
#define WONDER_EXAMPLES_ZMQ_AGENT_SWARM_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <ranges>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <wonder/concepts/transport.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/negotiation/agent_driver.hpp>
#include <wonder/negotiation/partition.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/synthetic_environment.hpp>

namespace zmq_agent {

//! The swarm of one negotiation, a pure function of its fields.
struct SwarmSpec {
    std::size_t agents = 10;
    std::size_t candidates = 8;
    std::size_t latent = 28;  ///< 28 floats + score + ids: the paper's 1024-bit proposal
    std::uint64_t seed = 1;
    wonder::NegotiationParams params;
};

//! Environment, model, policy and partition of a SwarmSpec; identical in every process.
struct Swarm {
    explicit Swarm(const SwarmSpec& spec)
        : environment(spec.agents, spec.candidates, wonder::derive_seed(spec.seed, 1)),
          model(spec.latent, wonder::derive_seed(spec.seed, 2)),
          partition(wonder::Partition::cliques(wonder::a2a_graph(environment))) {}

    wonder::reference::SyntheticEnvironment environment;
    wonder::reference::SyntheticModel model;
    wonder::reference::GreedyPolicy policy;
    wonder::Partition partition;
};

using Environment = wonder::reference::SyntheticEnvironment;
using Driver = wonder::
    AgentDriver<Environment, wonder::reference::SyntheticModel, wonder::reference::GreedyPolicy>;
using Outcome = wonder::AgentOutcome<Environment::Trajectory>;

//! FNV-1a (64 bit) of every packet an agent heard: per message in sender order, the slot index,
//! the sender, the length in bits and the bytes. Two runs that carried the same bits give the
//! same digest.
class PacketDigest {
public:
    void add(std::uint64_t slot, const wonder::ReceivedMessage& message) {
        mix(slot, 8);
        mix(message.from.value(), 4);
        mix(message.bits, 8);
        for (const std::byte b : message.bytes) {
            byte(static_cast<std::uint8_t>(b));
        }
    }
    [[nodiscard]] std::uint64_t value() const noexcept { return hash_; }

private:
    void mix(std::uint64_t value, std::size_t width) {
        for (std::size_t i = 0; i < width; ++i) {
            byte(static_cast<std::uint8_t>(value >> (8 * i)));
        }
    }
    void byte(std::uint8_t b) {
        hash_ ^= b;
        hash_ *= 0x100000001B3ULL;
    }
    std::uint64_t hash_ = 0xCBF29CE484222325ULL;
};

//! A Transport that passes everything to `inner` and digests the inboxes of `watched` agents
//! after every deliver(), in sender order whatever order the inner transport keeps.
template <class Inner>
class DigestingTransport {
public:
    DigestingTransport(Inner& inner, std::vector<wonder::AgentId> watched)
        : inner_(&inner), watched_(std::move(watched)), digests_(watched_.size()) {}

    void send(wonder::AgentId from,
              std::span<const wonder::AgentId> to,
              std::span<const std::byte> bytes,
              std::size_t bits) {
        inner_->send(from, to, bytes, bits);
    }
    void deliver() {
        inner_->deliver();
        for (std::size_t w = 0; w < watched_.size(); ++w) {
            const auto& inbox = inner_->inbox(watched_[w]);
            sorted_.assign(std::ranges::begin(inbox), std::ranges::end(inbox));
            std::stable_sort(sorted_.begin(), sorted_.end(),
                             [](const auto& a, const auto& b) { return a.from < b.from; });
            for (const auto& message : sorted_) {
                digests_[w].add(slot_, message);
            }
        }
        ++slot_;
    }
    [[nodiscard]] decltype(auto) inbox(wonder::AgentId agent) const { return inner_->inbox(agent); }
    //! The digest of watched agent `agent`.
    [[nodiscard]] std::uint64_t digest(wonder::AgentId agent) const {
        const auto it = std::find(watched_.begin(), watched_.end(), agent);
        if (it == watched_.end()) {
            wonder::detail::fail(wonder::ErrorCode::invalid_argument, "agent ", agent,
                                 " is not watched");
        }
        return digests_[static_cast<std::size_t>(it - watched_.begin())].value();
    }

private:
    Inner* inner_;
    std::vector<wonder::AgentId> watched_;
    std::vector<PacketDigest> digests_;
    std::vector<wonder::ReceivedMessage> sorted_;
    std::uint64_t slot_ = 0;
};

//! An agent's report: its outcome, the digest of what it heard and the bits its transport
//! carried, as one line of key=value fields (floats in hexadecimal, exact).
struct Report {
    Outcome outcome;
    std::uint64_t digest = 0;
    std::size_t received_bits = 0;
};

inline const char* source_name(wonder::PlanSource source) {
    switch (source) {
        case wonder::PlanSource::committed:
            return "committed";
        case wonder::PlanSource::best_local:
            return "best_local";
        case wonder::PlanSource::hover:
            return "hover";
        case wonder::PlanSource::base:
            return "base";
    }
    return "?";
}

inline std::string format_report(const Report& report) {
    const Outcome& o = report.outcome;
    std::ostringstream out;
    auto list = [&out](const char* key, const auto& values) {
        out << ' ' << key << '=';
        for (std::size_t k = 0; k < values.size(); ++k) {
            out << (k == 0 ? "" : ",") << values[k];
        }
    };
    out << "report agent=" << o.agent << " choice=";
    if (o.choice) {
        out << *o.choice;
    } else {
        out << '-';
    }
    out << " source=" << source_name(o.source) << " commit=";
    if (o.commit) {
        char score[64];
        std::snprintf(score, sizeof score, "%a", static_cast<double>(o.commit->score));
        out << o.commit->candidate << '/' << o.commit->trajectory << '/' << o.commit->round << '/'
            << score;
    } else {
        out << '-';
    }
    out << " active=" << o.active << " ended=" << o.ended
        << " proposing_rounds=" << o.proposing_rounds << " slots=" << o.slots
        << " delivered_bits=" << o.delivered_bits << " received_bits=" << report.received_bits
        << " digest=" << report.digest;
    list("transmissions", o.traffic.transmissions);
    list("deliveries", o.traffic.deliveries);
    list("bits", o.traffic.bits_sent);
    list("proposals", o.traffic.proposals_sent);
    list("proposal_bits", o.traffic.proposal_bits_sent);
    return out.str();
}

//! Reads a line of format_report back; throws wonder::Error naming what is wrong.
inline Report parse_report(const std::string& line) {
    std::istringstream in(line);
    std::string word;
    in >> word;
    if (word != "report") {
        wonder::detail::fail(wonder::ErrorCode::parse_error, "not a report line: '", line, "'");
    }
    std::map<std::string, std::string> fields;
    while (in >> word) {
        const auto eq = word.find('=');
        if (eq == std::string::npos) {
            wonder::detail::fail(wonder::ErrorCode::parse_error, "report field '", word,
                                 "' has no '='");
        }
        fields[word.substr(0, eq)] = word.substr(eq + 1);
    }
    auto field = [&](const char* key) -> const std::string& {
        const auto it = fields.find(key);
        if (it == fields.end()) {
            wonder::detail::fail(wonder::ErrorCode::parse_error, "report lacks '", key, "': '",
                                 line, "'");
        }
        return it->second;
    };
    auto number = [&](const char* key) {
        return std::stoull(field(key));
    };
    auto array = [&](const char* key, auto& values) {
        std::istringstream items(field(key));
        std::string item;
        for (auto& value : values) {
            if (!std::getline(items, item, ',')) {
                wonder::detail::fail(wonder::ErrorCode::parse_error, "report field '", key,
                                     "' is short: '", line, "'");
            }
            value = std::stoull(item);
        }
    };
    Report report;
    Outcome& o = report.outcome;
    o.agent = wonder::AgentId{static_cast<std::uint32_t>(number("agent"))};
    if (field("choice") != "-") {
        o.choice = wonder::CandidateIndex{static_cast<std::uint32_t>(number("choice"))};
    }
    const std::string& source = field("source");
    for (const auto s : {wonder::PlanSource::committed, wonder::PlanSource::best_local,
                         wonder::PlanSource::hover, wonder::PlanSource::base}) {
        if (source == source_name(s)) {
            o.source = s;
        }
    }
    if (field("commit") != "-") {
        unsigned candidate = 0;
        unsigned trajectory = 0;
        unsigned round = 0;
        double score = 0.0;
        if (std::sscanf(field("commit").c_str(), "%u/%u/%u/%la", &candidate, &trajectory, &round,
                        &score) != 4) {
            wonder::detail::fail(wonder::ErrorCode::parse_error, "bad commit field in '", line,
                                 "'");
        }
        o.commit = wonder::Commit<std::uint32_t>{o.agent, wonder::CandidateIndex{candidate},
                                                 trajectory, round, static_cast<float>(score)};
    }
    o.active = number("active") != 0;
    o.ended = number("ended") != 0;
    o.proposing_rounds = static_cast<std::uint32_t>(number("proposing_rounds"));
    o.slots = number("slots");
    o.delivered_bits = number("delivered_bits");
    report.received_bits = number("received_bits");
    report.digest = number("digest");
    array("transmissions", o.traffic.transmissions);
    array("deliveries", o.traffic.deliveries);
    array("bits", o.traffic.bits_sent);
    array("proposals", o.traffic.proposals_sent);
    array("proposal_bits", o.traffic.proposal_bits_sent);
    return report;
}

}  // namespace zmq_agent

#endif  // WONDER_EXAMPLES_ZMQ_AGENT_SWARM_HPP
