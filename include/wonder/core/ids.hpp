//! @file ids.hpp
//! @brief Strong integer ids for agents, subgraphs and candidates, so they cannot be mixed up.
#ifndef WONDER_CORE_IDS_HPP
#define WONDER_CORE_IDS_HPP

#include <compare>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <ostream>

namespace wonder {

//! An integer wrapped in a type of its own. Agents are numbered 0..N-1 by the Environment, so an
//! AgentId doubles as an index; `index()` says so where it is used that way.
template <class Tag>
class StrongId {
public:
    using rep_type = std::uint32_t;

    constexpr StrongId() noexcept = default;
    constexpr explicit StrongId(rep_type value) noexcept : value_(value) {}

    //! The raw number.
    [[nodiscard]] constexpr rep_type value() const noexcept { return value_; }
    //! The number as a container index.
    [[nodiscard]] constexpr std::size_t index() const noexcept { return value_; }

    friend constexpr auto operator<=>(StrongId, StrongId) noexcept = default;
    friend std::ostream& operator<<(std::ostream& out, StrongId id) { return out << id.value_; }

private:
    rep_type value_ = 0;
};

//! An agent (a UAV). Environments number agents densely from 0.
using AgentId = StrongId<struct AgentIdTag>;
//! A subgraph of the A2A partition, numbered densely from 0.
using SubgraphId = StrongId<struct SubgraphIdTag>;
//! Position of a trajectory in its agent's feasible set.
using CandidateIndex = StrongId<struct CandidateIndexTag>;

//! Id from a container index (checked by the caller).
[[nodiscard]] constexpr AgentId agent_at(std::size_t index) noexcept {
    return AgentId{static_cast<AgentId::rep_type>(index)};
}

}  // namespace wonder

template <class Tag>
struct std::hash<wonder::StrongId<Tag>> {
    std::size_t operator()(wonder::StrongId<Tag> id) const noexcept {
        return std::hash<std::uint32_t>{}(id.value());
    }
};

#endif  // WONDER_CORE_IDS_HPP
