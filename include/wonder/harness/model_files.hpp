//! @file model_files.hpp
//! @brief Which model file each learned method loads: the one table that the method registry
//! (learned_methods.hpp, add_learned_methods), the command line's messages and the sweep
//! manifests (which record the digests of the files a sweep's methods load) all read.
//!
//! A models folder holds up to five files, one per role; a method loads exactly one of them.
//! add_learned_methods registers the methods of a role when its file is given, and
//! tests/harness/model_files.test.cpp checks that the names it registers are this table's.
#ifndef WONDER_HARNESS_MODEL_FILES_HPP
#define WONDER_HARNESS_MODEL_FILES_HPP

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace wonder::harness {

//! The model files of a models folder (the members of LearnedModelFiles).
enum class ModelRole : std::uint8_t {
    wonder,          //!< JEPA world model and election after stage 3 (`wonder train`)
    stage2,          //!< the same after stage 2, before the alternations
    direct_ranking,  //!< the DR world model and its election (`wonder train --variant dr`)
    mappo,           //!< MAPPO's actor and critic (`wonder train-mappo`)
    magi,            //!< MAGI's actor and critic (`wonder train-magi`)
};

//! A role's file: its name in a models folder and the key a sweep manifest records its digest
//! under.
struct ModelFileName {
    ModelRole role;
    std::string_view file;
    std::string_view key;
};

//! Every role's file, in the order of ModelRole.
inline constexpr std::array<ModelFileName, 5> model_file_names{{
    {ModelRole::wonder, "wonder.wnn", "wonder"},
    {ModelRole::stage2, "wonder-stage2.wnn", "stage2"},
    {ModelRole::direct_ranking, "wonder-dr.wnn", "dr"},
    {ModelRole::mappo, "mappo.wnn", "mappo"},
    {ModelRole::magi, "magi.wnn", "magi"},
}};

//! The file of a role.
[[nodiscard]] constexpr const ModelFileName& model_file_name(ModelRole role) noexcept {
    return model_file_names[static_cast<std::size_t>(role)];
}

//! A learned method and the role of the file it loads.
struct LearnedMethodFile {
    std::string_view method;
    ModelRole role;
};

//! Every learned method (the rows of learned_methods.hpp's table).
inline constexpr std::array<LearnedMethodFile, 8> learned_method_files{{
    {"wonder", ModelRole::wonder},
    {"wonder-no-election", ModelRole::wonder},
    {"wonder-r1", ModelRole::wonder},
    {"stacca-learned", ModelRole::wonder},
    {"wonder-no-alternating", ModelRole::stage2},
    {"wonder-dr", ModelRole::direct_ranking},
    {"mappo", ModelRole::mappo},
    {"magi", ModelRole::magi},
}};

//! The role of the file `method` loads; empty for a method that loads none.
[[nodiscard]] constexpr std::optional<ModelRole> model_role_of(std::string_view method) noexcept {
    for (const LearnedMethodFile& m : learned_method_files) {
        if (m.method == method) {
            return m.role;
        }
    }
    return std::nullopt;
}

static_assert(
    [] {
        for (std::size_t i = 0; i < model_file_names.size(); ++i) {
            if (static_cast<std::size_t>(model_file_names[i].role) != i) {
                return false;
            }
        }
        return true;
    }(),
    "model_file_names is in the order of ModelRole");

}  // namespace wonder::harness

#endif  // WONDER_HARNESS_MODEL_FILES_HPP
