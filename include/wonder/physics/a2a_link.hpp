//! @file a2a_link.hpp
//! @brief A2A links between UAVs (`eq:a2a_geometry_pathloss`), backhaul roots
//! (`eq:backhaul_root_set`) and gateway connectivity C (`eq:connectivity_metric`).
//!
//! Path loss: 3GPP TR 36.777 Annex B, the aerial-vehicle extension of TR 38.901's UMa model
//! ("UMa-AV"), with f_c in GHz and d_3D in metres:
//! - LoS: PL = 28 + 22 log10(d_3D) + 20 log10(f_c) (38.901 UMa PL1; with both ends at 70 m the
//!   38.901 breakpoint lies beyond 200 km, so PL1 is the whole LoS curve).
//! - NLoS: PL = max(PL_LoS, -17.5 + (46 - 7 log10 h_eff) log10(d_3D) + 20 log10(40 pi f_c / 3)).
//! Why not plain 38.901 UMa: its NLoS term 13.54 + 39.08 log10 d + 20 log10 f - 0.6 (h_UT - 1.5)
//! is only valid for h_UT <= 22.5 m; at h_eff = 70 m the height term (-41 dB) drives it below
//! LoS, so max(LoS, NLoS) would make NLoS = LoS and buildings would never cut a link. 36.777's
//! UMa-AV NLoS is fitted for aerial heights up to 100 m and keeps h_eff as the paper's
//! PL^N(d, f_c; h_eff) does. The max() with LoS (38.901's convention) keeps NLoS >= LoS at very
//! short range.
//!
//! Blockage: where the straight segment between the UAVs crosses building surfaces, each
//! crossing adds the TR 38.901 §7.4.3 (Table 7.4.3-1) material penetration loss, and the length
//! inside buildings adds the 38.901 O2I indoor loss of 0.5 dB/m. Material mapping: concrete,
//! marble, brick, ground and unknown use "concrete" (5 + 4 f dB); glass and metal use
//! "IRR glass" (23 + 0.3 f dB; metal-coated glazing, the closest entry to a metal facade); wood
//! uses "wood" (4.85 + 0.12 f dB). At 3.5 GHz: concrete 19 dB, IRR glass 24.05 dB, wood 5.27 dB.
//! Every budget also subtracts A2aParams::margin_db (20 dB by default: fading and shadowing,
//! calibrated so that the connectivity constraint binds; LoS range 288 m, NLoS 107 m).
//! A link is up iff both directions receive at least the threshold (two-way rule); the budget is
//! computed over one canonical ordering of the pair, so links are reciprocal by construction.
#ifndef WONDER_PHYSICS_A2A_LINK_HPP
#define WONDER_PHYSICS_A2A_LINK_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include <wonder/core/graph.hpp>
#include <wonder/error.hpp>
#include <wonder/physics/embree_scene.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

//! A2A and backhaul parameters (`tab:params`).
struct A2aParams {
    double frequency_hz = 3.5e9;        //!< f_c
    double tx_power_dbm = 23.0;         //!< P_i^{A2A}
    double antenna_gain_dbi = 0.0;      //!< G_i = G_j, omnidirectional
    double threshold_dbm = -90.0;       //!< link threshold, both directions
    double h_eff = 70.0;                //!< effective UAV antenna height in PL^N
    double backhaul_radius = 150.0;     //!< calibrated direct-access radius around the gateway
    bool penetration = true;            //!< add per-crossing and indoor losses where blocked
    double indoor_loss_db_per_m = 0.5;  //!< 38.901 O2I indoor loss
    //! Link margin subtracted from every budget: 10 dB for small-scale fading (Rician, ~99 %
    //! reliability) plus 10 dB for shadowing (about 1.645 sigma with 36.777's NLoS sigma of
    //! 6 dB). It is also the calibration that makes the connectivity constraint bind: with 0 dB
    //! the LoS range at -90 dBm is 2.3 km and no spread in a 700 m window ever breaks a link
    //! (docs/radio-physics.md gives the figures over seeds 0-5).
    double margin_db = 20.0;

    //! Throws wonder::Error on a non-physical value.
    void validate() const {
        if (!(frequency_hz > 0.0) || !std::isfinite(frequency_hz) || !std::isfinite(tx_power_dbm) ||
            !std::isfinite(antenna_gain_dbi) || !std::isfinite(threshold_dbm) || !(h_eff > 0.0) ||
            !std::isfinite(h_eff) || !(backhaul_radius >= 0.0) || !std::isfinite(backhaul_radius) ||
            !(indoor_loss_db_per_m >= 0.0)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "A2A parameters: frequency ",
                                 frequency_hz, " Hz, h_eff ", h_eff, " m, backhaul radius ",
                                 backhaul_radius, " m (need positive, finite values)");
        }
    }
};

//! Distances below this are evaluated at it (the formulas are fitted from 10 m; the clamp only
//! keeps coincident UAVs finite).
inline constexpr double a2a_min_distance = 1.0;

//! LoS A2A path loss, dB (TR 36.777 UMa-AV LoS = TR 38.901 UMa PL1).
[[nodiscard]] inline double a2a_los_path_loss_db(double d3d_m, double frequency_hz) noexcept {
    const double d = std::max(d3d_m, a2a_min_distance);
    return 28.0 + 22.0 * std::log10(d) + 20.0 * std::log10(frequency_hz / 1e9);
}

//! NLoS A2A path loss, dB (TR 36.777 UMa-AV NLoS, floored at LoS): PL^N(d, f_c; h_eff).
[[nodiscard]] inline double a2a_nlos_path_loss_db(double d3d_m,
                                                  double frequency_hz,
                                                  double h_eff) noexcept {
    const double d = std::max(d3d_m, a2a_min_distance);
    const double fc = frequency_hz / 1e9;
    const double nlos = -17.5 + (46.0 - 7.0 * std::log10(h_eff)) * std::log10(d) +
                        20.0 * std::log10(40.0 * std::numbers::pi * fc / 3.0);
    return std::max(a2a_los_path_loss_db(d, frequency_hz), nlos);
}

//! Loss of one crossing of a building surface of this material, dB (38.901 Table 7.4.3-1).
[[nodiscard]] inline double penetration_loss_db(Material material, double frequency_hz) noexcept {
    const double f = frequency_hz / 1e9;
    switch (material) {
        case Material::glass:
        case Material::metal:
            return 23.0 + 0.3 * f;
        case Material::wood:
        case Material::plasterboard:
        case Material::ceiling_board:
        case Material::chipboard:
        case Material::plywood:
        case Material::floorboard:
            return 4.85 + 0.12 * f;
        case Material::concrete:
        case Material::marble:
        case Material::brick:
        case Material::ground:
        case Material::very_dry_ground:
        case Material::wet_ground:
        case Material::unknown:
            return 5.0 + 4.0 * f;
    }
    return 5.0 + 4.0 * f;
}

//! The link budget of one UAV pair (`eq:a2a_geometry_pathloss` and the received power below it).
//! A distance beyond which no A2A link of these parameters can be up: the LoS path loss, the
//! smallest PL the model gives at a distance (PL^N >= PL^L, penetration >= 0), already exceeds
//! the budget there. 0 when even 1 m is too far.
[[nodiscard]] inline double a2a_max_range(const A2aParams& params) noexcept {
    const double budget = params.tx_power_dbm + 2.0 * params.antenna_gain_dbi - params.margin_db -
                          params.threshold_dbm;
    const double at_1m = a2a_los_path_loss_db(a2a_min_distance, params.frequency_hz);
    if (!(budget >= at_1m)) {
        return 0.0;
    }
    // 28 + 22 log10 d + 20 log10 f_GHz = budget.
    return std::pow(10.0, (budget - at_1m) / 22.0);
}

struct LinkBudget {
    bool los = true;              //!< l_ij: the segment meets no surface
    std::size_t crossings = 0;    //!< building surfaces crossed
    double distance_m = 0.0;      //!< d_ij
    double path_loss_db = 0.0;    //!< PL^L or PL^N
    double penetration_db = 0.0;  //!< crossings and indoor length
    double rx_power_dbm = 0.0;    //!< P^{rx}_{i->j} (= P^{rx}_{j->i}: same powers and gains)
    bool up = false;              //!< both directions >= threshold
};

//! Budget of the link between UAVs at a and b. The pair is traced in one canonical order
//! (lexicographically smaller position first), so budget(a, b) == budget(b, a) exactly.
[[nodiscard]] inline LinkBudget a2a_link_budget(const EmbreeScene& tracer,
                                                Vec3 a,
                                                Vec3 b,
                                                const A2aParams& params,
                                                std::vector<Crossing>& scratch) {
    if (std::tie(b.x, b.y, b.z) < std::tie(a.x, a.y, a.z)) {
        std::swap(a, b);
    }
    LinkBudget out;
    out.distance_m = norm(b - a);
    tracer.crossings({a, b}, scratch);
    out.crossings = scratch.size();
    out.los = scratch.empty();
    if (out.los) {
        out.path_loss_db = a2a_los_path_loss_db(out.distance_m, params.frequency_hz);
    } else {
        out.path_loss_db = a2a_nlos_path_loss_db(out.distance_m, params.frequency_hz, params.h_eff);
        if (params.penetration) {
            for (const auto& c : scratch) {
                out.penetration_db += penetration_loss_db(c.material, params.frequency_hz);
            }
            // Entry/exit pairs bound the stretches inside buildings; an odd count (segment
            // ending inside a mesh) runs the last stretch to the end.
            for (std::size_t k = 0; k < scratch.size(); k += 2) {
                const double end =
                    k + 1 < scratch.size() ? scratch[k + 1].distance : out.distance_m;
                out.penetration_db += params.indoor_loss_db_per_m * (end - scratch[k].distance);
            }
        }
    }
    const double forward = params.tx_power_dbm + 2.0 * params.antenna_gain_dbi - out.path_loss_db -
                           out.penetration_db - params.margin_db;
    const double backward = forward;  // same transmit power and gains at both ends
    out.rx_power_dbm = forward;
    out.up = forward >= params.threshold_dbm && backward >= params.threshold_dbm;
    return out;
}

//! Convenience overload with its own scratch buffer.
[[nodiscard]] inline LinkBudget a2a_link_budget(const EmbreeScene& tracer,
                                                Vec3 a,
                                                Vec3 b,
                                                const A2aParams& params) {
    std::vector<Crossing> scratch;
    return a2a_link_budget(tracer, a, b, params, scratch);
}

//! The A2A graph at one state, its backhaul roots and gateway connectivity.
struct A2aNetwork {
    Graph graph;                          //!< (V, E): i ~ j iff the link is up
    std::vector<std::uint8_t> root;       //!< 1 for members of the root set R_t
    std::vector<std::uint8_t> connected;  //!< 1_i(S_t; e): a path to some root
    double connectivity = 1.0;            //!< C(S_t; e); 1 for an empty swarm
};

//! The root set R_t (`eq:backhaul_root_set`): the backhaul threshold is calibrated to a
//! horizontal radius, so a UAV is a root iff it lies within `radius` of the gateway in xy.
[[nodiscard]] inline std::vector<std::uint8_t> backhaul_roots(std::span<const Vec3> uavs,
                                                              Point2 gateway,
                                                              double radius) {
    std::vector<std::uint8_t> root(uavs.size(), 0);
    for (std::size_t i = 0; i < uavs.size(); ++i) {
        root[i] = std::hypot(uavs[i].x - gateway[0], uavs[i].y - gateway[1]) <= radius ? 1 : 0;
    }
    return root;
}

//! Gateway connectivity over a graph (`eq:connectivity_metric`): a UAV is connected when its
//! component holds a root; C is the connected fraction (1 for an empty swarm).
inline void gateway_connectivity(A2aNetwork& net) {
    const std::size_t n = net.graph.vertex_count();
    net.connected.assign(n, 0);
    if (n == 0) {
        net.connectivity = 1.0;
        return;
    }
    const auto label = net.graph.components();
    std::vector<std::uint8_t> rooted(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        if (net.root[i] != 0) {
            rooted[label[i]] = 1;
        }
    }
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
        net.connected[i] = rooted[label[i]];
        count += rooted[label[i]];
    }
    net.connectivity = static_cast<double>(count) / static_cast<double>(n);
}

//! Link budgets cached by pair of quantised positions (UAVs move on a lattice, so the same
//! pairs recur across candidate plans and steps). Not thread-safe.
class LinkCache {
public:
    LinkCache(const EmbreeScene& tracer, A2aParams params = {}, double quantum = 0.5)
        : tracer_(&tracer), params_(params), quantum_(quantum) {
        params_.validate();
        if (!(quantum > 0.0) || !std::isfinite(quantum)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "link cache quantum ", quantum,
                                 " m must be positive");
        }
    }

    //! The parameters in use.
    [[nodiscard]] const A2aParams& params() const noexcept { return params_; }

    //! Budget between UAVs at a and b (cached; symmetric).
    [[nodiscard]] const LinkBudget& budget(Vec3 a, Vec3 b) {
        for (const Vec3& p : {a, b}) {
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
                wonder::detail::fail(ErrorCode::invalid_input, "UAV position (", p.x, ", ", p.y,
                                     ", ", p.z, ") is not finite");
            }
        }
        Key ka = quantise(a);
        Key kb = quantise(b);
        if (kb < ka) {
            std::swap(ka, kb);
        }
        const PairKey key{ka, kb};
        if (const auto it = table_.find(key); it != table_.end()) {
            return it->second;
        }
        if (table_.size() >= max_entries) {
            table_.clear();  // a coarse bound; lattice runs stay far below it
        }
        return table_
            .emplace(key, a2a_link_budget(*tracer_, point(ka), point(kb), params_, scratch_))
            .first->second;
    }

    //! The A2A network at one state: links, roots and connectivity.
    [[nodiscard]] A2aNetwork network(std::span<const Vec3> uavs, Point2 gateway) {
        A2aNetwork net;
        net.graph = Graph(uavs.size());
        for (std::size_t i = 0; i < uavs.size(); ++i) {
            for (std::size_t j = i + 1; j < uavs.size(); ++j) {
                if (budget(uavs[i], uavs[j]).up) {
                    net.graph.add_edge(i, j);
                }
            }
        }
        net.graph.finalise();
        net.root = backhaul_roots(uavs, gateway, params_.backhaul_radius);
        gateway_connectivity(net);
        return net;
    }

    //! Cached pairs.
    [[nodiscard]] std::size_t size() const noexcept { return table_.size(); }

    //! Entries kept before the table is flushed.
    static constexpr std::size_t max_entries = 1U << 22U;

private:
    using Key = std::tuple<std::int64_t, std::int64_t, std::int64_t>;
    using PairKey = std::pair<Key, Key>;
    struct PairHash {
        std::size_t operator()(const PairKey& k) const noexcept {
            std::uint64_t h = 0xCBF29CE484222325ULL;
            for (const std::int64_t v :
                 {std::get<0>(k.first), std::get<1>(k.first), std::get<2>(k.first),
                  std::get<0>(k.second), std::get<1>(k.second), std::get<2>(k.second)}) {
                h = (h ^ static_cast<std::uint64_t>(v)) * 0x100000001B3ULL;
                h ^= h >> 29U;
            }
            return static_cast<std::size_t>(h);
        }
    };

    [[nodiscard]] Key quantise(Vec3 p) const noexcept {
        return {std::llround(p.x / quantum_), std::llround(p.y / quantum_),
                std::llround(p.z / quantum_)};
    }
    [[nodiscard]] Vec3 point(const Key& k) const noexcept {
        return {static_cast<double>(std::get<0>(k)) * quantum_,
                static_cast<double>(std::get<1>(k)) * quantum_,
                static_cast<double>(std::get<2>(k)) * quantum_};
    }

    const EmbreeScene* tracer_;
    A2aParams params_;
    double quantum_;
    std::unordered_map<PairKey, LinkBudget, PairHash> table_;
    std::vector<Crossing> scratch_;
};

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_A2A_LINK_HPP
