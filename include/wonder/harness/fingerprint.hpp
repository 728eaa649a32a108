//! @file fingerprint.hpp
//! @brief The simulator configuration a learned model was trained on, as one canonical string
//! stored in its model file (nn/model_io.hpp metadata "fingerprint"), so that loading the model
//! under another configuration can say what differs.
//!
//! It lists every parameter a learned model's inputs or labels depend on: the A2G link budget
//! and propagation switches, the A2A model, mobility, the metric definitions, the service-grid
//! cell, and the deployment input's layout. Entries are `key=value` separated by spaces; two
//! fingerprints compare entry by entry.
#ifndef WONDER_HARNESS_FINGERPRINT_HPP
#define WONDER_HARNESS_FINGERPRINT_HPP

#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <wonder/onboard/deployment_input.hpp>
#include <wonder/physics/metrics.hpp>
#include <wonder/swarm/radio_environment.hpp>

namespace wonder::harness {

//! The fingerprint of a simulator configuration with service cells of `cell` metres.
[[nodiscard]] inline std::string simulator_fingerprint(const swarm::RadioEnvironmentParams& p,
                                                       double cell) {
    std::ostringstream out;
    const auto put = [&](const char* key, double v) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.9g", v);
        out << key << '=' << buf << ' ';
    };
    out << "wonder-sim=1 ";
    put("a2g.f", p.a2g.frequency_hz);
    put("a2g.B", p.a2g.bandwidth_hz);
    put("a2g.eirp", p.a2g.rs_eirp_dbm);
    put("a2g.noise", p.a2g.thermal_noise_dbm_hz);
    put("a2g.nf", p.a2g.noise_figure_db);
    // The propagation configuration (physics/propagation.hpp). The three keys of the field
    // before issue 10 keep their names and values; every later switch is listed only where it
    // differs from Propagation::first_order(), so a model trained on that field still matches
    // `--propagation first-order` and differs, by name, from any other configuration.
    const physics::Propagation& prop = p.a2g.propagation;
    const physics::Propagation old = physics::Propagation::first_order();
    put("a2g.walls", prop.wall_reflections ? 1 : 0);
    put("a2g.ground", prop.ground_reflection ? 1 : 0);
    put("a2g.ground_coef", physics::reflection_coefficient(physics::Material::ground));
    const auto put_changed = [&](const char* key, double v, double before) {
        if (v != before) {
            put(key, v);
        }
    };
    put_changed("a2g.los", prop.los ? 1 : 0, old.los ? 1 : 0);
    put_changed("a2g.order", prop.reflection_order, old.reflection_order);
    put_changed("a2g.depth", prop.max_depth, old.max_depth);
    put_changed("a2g.transmission", prop.transmission ? 1 : 0, old.transmission ? 1 : 0);
    put_changed("a2g.interior_db_m", prop.interior_loss_db_per_m, old.interior_loss_db_per_m);
    put_changed("a2g.diffraction_edges", prop.diffraction ? prop.diffraction_edges : 0,
                old.diffraction ? old.diffraction_edges : 0);
    put_changed("a2g.deygout_correction", prop.diffraction && prop.deygout_correction ? 1 : 0,
                old.diffraction && old.deygout_correction ? 1 : 0);
    put_changed("a2g.materials", static_cast<double>(static_cast<int>(prop.materials)),
                static_cast<double>(static_cast<int>(old.materials)));
    put_changed("a2g.outer_sides", prop.outer_side_only ? 1 : 0, old.outer_side_only ? 1 : 0);
    put_changed("a2g.parity_sides", prop.parity_sides ? 1 : 0, old.parity_sides ? 1 : 0);
    put("a2a.f", p.a2a.frequency_hz);
    put("a2a.tx", p.a2a.tx_power_dbm);
    put("a2a.gain", p.a2a.antenna_gain_dbi);
    put("a2a.threshold", p.a2a.threshold_dbm);
    put("a2a.h_eff", p.a2a.h_eff);
    put("a2a.backhaul", p.a2a.backhaul_radius);
    put("a2a.penetration", p.a2a.penetration ? 1 : 0);
    put("a2a.margin", p.a2a.margin_db);
    put("mob.step", p.mobility.step);
    put("mob.alt", p.mobility.altitude);
    put("mob.H", static_cast<double>(p.mobility.horizon));
    put("met.cov", p.metrics.coverage_threshold_dbm);
    put("met.sinr", p.metrics.sinr_threshold_db);
    put("met.mu2", static_cast<double>(static_cast<int>(p.metrics.mu2)));
    for (std::size_t k = 0; k < physics::metric_count; ++k) {
        const std::string key = "met.w" + std::to_string(k + 1);
        put(key.c_str(), p.metrics.weights[k]);
    }
    put("grid.cell", cell);
    put("input", static_cast<double>(onboard::deployment_input_size));
    std::string s = out.str();
    if (!s.empty()) {
        s.pop_back();
    }
    return s;
}

//! The entries in which two fingerprints differ, as "key: trained A, now B" lines (empty when
//! they agree).
[[nodiscard]] inline std::vector<std::string> fingerprint_differences(const std::string& trained,
                                                                      const std::string& now) {
    const auto parse = [](const std::string& s) {
        std::map<std::string, std::string> m;
        std::istringstream in(s);
        std::string entry;
        while (in >> entry) {
            const auto eq = entry.find('=');
            m[entry.substr(0, eq)] = eq == std::string::npos ? "" : entry.substr(eq + 1);
        }
        return m;
    };
    const auto a = parse(trained);
    const auto b = parse(now);
    std::vector<std::string> out;
    for (const auto& [key, value] : a) {
        const auto it = b.find(key);
        if (it == b.end()) {
            out.push_back(key + ": trained " + value + ", now absent");
        } else if (it->second != value) {
            out.push_back(key + ": trained " + value + ", now " + it->second);
        }
    }
    for (const auto& [key, value] : b) {
        if (a.find(key) == a.end()) {
            out.push_back(key + ": not in the trained model, now " + value);
        }
    }
    return out;
}

}  // namespace wonder::harness

#endif  // WONDER_HARNESS_FINGERPRINT_HPP
