//! @file layer_norm.hpp
//! @brief Layer normalisation (Ba, Kiros & Hinton 2016) over the features of each sample, with a
//! learnable gain and bias: the normalisation MAPPO's networks apply to their input and after
//! every hidden layer (mappo_mlp.hpp).
//!
//! Layout as in mlp.hpp: one column per sample. For a column x of n features,
//!   mu = mean(x), var = mean((x - mu)^2) (biased, as PyTorch's nn.LayerNorm),
//!   s = 1 / sqrt(var + eps), xhat = (x - mu) s, y = gain .* xhat + bias,
//! with eps = 1e-5 (PyTorch's default). Backward, for g = dL/dy and h = gain .* g:
//!   dL/dgain = sum over columns of g .* xhat, dL/dbias = sum over columns of g,
//!   dL/dx = s (h - mean(h) - xhat mean(h .* xhat)).
//! tests/nn/layer_norm.test.cpp checks every gradient against central finite differences.
#ifndef WONDER_NN_LAYER_NORM_HPP
#define WONDER_NN_LAYER_NORM_HPP

#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include <wonder/error.hpp>

namespace wonder::nn {

//! PyTorch's nn.LayerNorm epsilon, added to the variance before the square root.
inline constexpr double layer_norm_epsilon = 1e-5;

//! What LayerNorm::forward keeps for backward: the normalised input and 1 / sqrt(var + eps) of
//! every column.
struct LayerNormCache {
    Eigen::MatrixXd normalised;  //!< xhat, features x batch
    Eigen::RowVectorXd inv_std;  //!< s, one per column
};

//! A layer normalisation's parameters, gain and bias (one each per feature). Like DenseLayer in
//! mlp.hpp, the same type holds the gradients with respect to them.
struct LayerNorm {
    Eigen::VectorXd gain;
    Eigen::VectorXd bias;

    //! The initial layer of PyTorch: gain 1, bias 0 (the identity on normalised inputs).
    [[nodiscard]] static LayerNorm identity(std::size_t features) {
        if (features == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "layer norm needs at least one feature");
        }
        const auto n = static_cast<Eigen::Index>(features);
        return {Eigen::VectorXd::Ones(n), Eigen::VectorXd::Zero(n)};
    }

    [[nodiscard]] std::size_t features() const noexcept {
        return static_cast<std::size_t>(gain.size());
    }

    //! Gradients of this layer's shape, all zero.
    [[nodiscard]] LayerNorm zero_gradients() const {
        return {Eigen::VectorXd::Zero(gain.size()), Eigen::VectorXd::Zero(bias.size())};
    }

    //! Sets gain and bias to zero, keeping the shape (for use as gradients).
    void zero() {
        gain.setZero();
        bias.setZero();
    }

    //! y for inputs x (features x batch).
    [[nodiscard]] Eigen::MatrixXd forward(const Eigen::MatrixXd& x) const {
        LayerNormCache cache;
        return forward(x, cache);
    }

    //! forward(x), keeping what backward() needs in `cache`.
    [[nodiscard]] Eigen::MatrixXd forward(const Eigen::MatrixXd& x, LayerNormCache& cache) const {
        check_input(x);
        const Eigen::RowVectorXd mean = x.colwise().mean();
        Eigen::MatrixXd centred = x.rowwise() - mean;
        const Eigen::RowVectorXd var =
            centred.array().square().colwise().sum().matrix() / static_cast<double>(x.rows());
        cache.inv_std = (var.array() + layer_norm_epsilon).rsqrt().matrix();
        cache.normalised = (centred.array().rowwise() * cache.inv_std.array()).matrix();
        Eigen::MatrixXd y = (cache.normalised.array().colwise() * gain.array()).matrix();
        y.colwise() += bias;
        return y;
    }

    //! Adds dL/dgain and dL/dbias to `grads` (from zero_gradients()) given dL/dy for the outputs
    //! of the forward pass that filled `cache`; returns dL/dx.
    Eigen::MatrixXd backward(const LayerNormCache& cache,
                             const Eigen::MatrixXd& grad_output,
                             LayerNorm& grads) const {
        if (grad_output.rows() != cache.normalised.rows() ||
            grad_output.cols() != cache.normalised.cols() || grads.gain.size() != gain.size() ||
            grads.bias.size() != bias.size()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "layer norm backward: gradient ",
                                 grad_output.rows(), "x", grad_output.cols(),
                                 " for a forward pass of ", cache.normalised.rows(), "x",
                                 cache.normalised.cols(), " and gradients of ", grads.gain.size(),
                                 " features (the layer has ", gain.size(), ")");
        }
        grads.gain += (grad_output.array() * cache.normalised.array()).rowwise().sum().matrix();
        grads.bias += grad_output.rowwise().sum();
        const Eigen::ArrayXXd h = grad_output.array().colwise() * gain.array();
        const Eigen::RowVectorXd mean_h = h.colwise().mean().matrix();
        const Eigen::RowVectorXd mean_hx = (h * cache.normalised.array()).colwise().mean().matrix();
        Eigen::ArrayXXd dx =
            (h.rowwise() - mean_h.array()) - cache.normalised.array().rowwise() * mean_hx.array();
        dx.rowwise() *= cache.inv_std.array();
        return dx.matrix();
    }

private:
    void check_input(const Eigen::MatrixXd& x) const {
        if (gain.size() == 0 || bias.size() != gain.size()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "layer norm has ", gain.size(),
                                 " gains and ", bias.size(),
                                 " biases (need the same, non-zero number)");
        }
        if (x.rows() != gain.size() || x.cols() == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument, "layer norm input is ", x.rows(), "x",
                                 x.cols(), ", expected ", gain.size(),
                                 " rows and at least one column");
        }
        if (!x.allFinite()) {
            wonder::detail::fail(ErrorCode::invalid_input,
                                 "layer norm input holds a non-finite value");
        }
    }
};

}  // namespace wonder::nn

#endif  // WONDER_NN_LAYER_NORM_HPP
