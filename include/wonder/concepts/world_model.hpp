//! @file world_model.hpp
//! @brief WorldModel: scores one agent's feasible set under the committed context it knows.
//!
//! Required expressions, for `const M& model`, `const AgentView<E>& view`,
//! `std::span<const Commit<trajectory_t<E>>> context` and `CandidateScores& out`:
//! | expression | result | why |
//! |---|---|---|
//! | `model.latent_dim()` | convertible to `std::size_t` | receivers decode latents of this width |
//! | `model.score(view, context, out)` | (any) | fills, for every candidate k of view.candidates, `out.score(k)` (υ = wᵀΔμ̂), `out.latent(k)` (z) and optionally `out.delta(k)` (Δμ̂) |
//!
//! `score` is const: a world model is a function of what the agent knows, so the protocol and
//! the centralised reference can call it in any order and get the same proposals. The driver
//! calls `out.reset(...)` before `score`; NaN scores are rejected with wonder::Error.
//!
//! A model may *exclude* a candidate by scoring it minus infinity (CandidateScores::exclude):
//! the agent never proposes it and never falls back on it, and an agent whose every candidate
//! is excluded keeps its base plan. This is how a constraint the agent can check on board (its
//! links, say) stays out of the pools without the election having to know about it. Plus
//! infinity is an ordinary (best) score.
#ifndef WONDER_CONCEPTS_WORLD_MODEL_HPP
#define WONDER_CONCEPTS_WORLD_MODEL_HPP

#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/error.hpp>

namespace wonder {

//! Output buffer for one agent's scored candidates; reuses its storage across calls.
class CandidateScores {
public:
    //! Sizes the buffer for `count` candidates; keeps capacity, zero-fills.
    void reset(std::size_t count, std::size_t latent_dim, std::size_t metric_dim) {
        count_ = count;
        latent_dim_ = latent_dim;
        metric_dim_ = metric_dim;
        scores_.assign(count, 0.0F);
        latents_.assign(count * latent_dim, 0.0F);
        deltas_.assign(count * metric_dim, 0.0F);
    }

    [[nodiscard]] std::size_t size() const noexcept { return count_; }
    [[nodiscard]] std::size_t latent_dim() const noexcept { return latent_dim_; }
    [[nodiscard]] std::size_t metric_dim() const noexcept { return metric_dim_; }

    //! The scalar score υ of candidate k.
    [[nodiscard]] float& score(std::size_t k) noexcept { return scores_[k]; }
    [[nodiscard]] float score(std::size_t k) const noexcept { return scores_[k]; }
    [[nodiscard]] const std::vector<float>& scores() const noexcept { return scores_; }

    //! Excludes candidate k (score minus infinity; see the file comment).
    void exclude(std::size_t k) noexcept { scores_[k] = -std::numeric_limits<float>::infinity(); }
    //! Whether candidate k is excluded.
    [[nodiscard]] bool excluded(std::size_t k) const noexcept {
        return scores_[k] == -std::numeric_limits<float>::infinity();
    }

    //! The latent z of candidate k (latent_dim() floats).
    [[nodiscard]] std::span<float> latent(std::size_t k) noexcept {
        return {latents_.data() + k * latent_dim_, latent_dim_};
    }
    [[nodiscard]] std::span<const float> latent(std::size_t k) const noexcept {
        return {latents_.data() + k * latent_dim_, latent_dim_};
    }

    //! The predicted metric change Δμ̂ of candidate k (metric_dim() floats).
    [[nodiscard]] std::span<float> delta(std::size_t k) noexcept {
        return {deltas_.data() + k * metric_dim_, metric_dim_};
    }
    [[nodiscard]] std::span<const float> delta(std::size_t k) const noexcept {
        return {deltas_.data() + k * metric_dim_, metric_dim_};
    }

    //! Throws wonder::Error if any score is NaN (it would break the total order).
    void check(AgentId agent) const {
        for (std::size_t k = 0; k < count_; ++k) {
            if (std::isnan(scores_[k])) {
                detail::fail(ErrorCode::model_error, "world model returned NaN score for agent ",
                             agent, " candidate ", k);
            }
        }
    }

private:
    std::size_t count_ = 0;
    std::size_t latent_dim_ = 0;
    std::size_t metric_dim_ = 0;
    std::vector<float> scores_;
    std::vector<float> latents_;
    std::vector<float> deltas_;
};

template <class M, class E>
concept WorldModel = Environment<E> && requires(const M& model,
                                                const AgentView<E>& view,
                                                std::span<const Commit<trajectory_t<E>>> context,
                                                CandidateScores& out) {
    { model.latent_dim() } -> std::convertible_to<std::size_t>;
    model.score(view, context, out);
};

}  // namespace wonder

#endif  // WONDER_CONCEPTS_WORLD_MODEL_HPP
