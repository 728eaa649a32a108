//! @file mlp.hpp
//! @brief A small multilayer perceptron with hand-derived gradients: the building block of the
//! JEPA encoders and predictors and of the election actor and critic (SPEC §3).
//!
//! Layout: a batch is a matrix with one column per sample (input_size x batch). Layer l maps
//! a_l to z_l = W_l a_l + b_l and a_{l+1} = act(z_l), with the hidden activation on every layer
//! but the last and the output activation on the last. Backpropagation, for dL/da_{l+1} = g:
//! dL/dz_l = g .* act'(z_l), dL/dW_l = dL/dz_l a_l^T, dL/db_l = sum over the batch of dL/dz_l,
//! dL/da_l = W_l^T dL/dz_l. tests/nn/mlp.test.cpp checks every gradient against central
//! finite differences.
//!
//! Initialisation is seeded (core/rng.hpp): weights uniform in +-sqrt(6 / fan_in) before a ReLU
//! (He) and +-sqrt(6 / (fan_in + fan_out)) otherwise (Glorot), biases 0.
#ifndef WONDER_NN_MLP_HPP
#define WONDER_NN_MLP_HPP

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>

namespace wonder::nn {

//! Elementwise activation of a layer.
enum class Activation : std::uint8_t {
    identity,  ///< a = z
    relu,      ///< a = max(z, 0); derivative 0 at z = 0
    tanh,      ///< a = tanh(z)
};

//! Layer widths and activations of an Mlp.
struct MlpShape {
    //! Widths from input to output: at least two entries, each in [1, max_width].
    std::vector<std::size_t> sizes;
    Activation hidden = Activation::relu;      //!< on every layer but the last
    Activation output = Activation::identity;  //!< on the last layer

    static constexpr std::size_t max_width = std::size_t{1} << 16U;

    //! Throws wonder::Error naming the problem.
    void validate() const {
        if (sizes.size() < 2) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "MLP shape needs an input and an output width, got ", sizes.size(),
                                 " widths");
        }
        for (std::size_t i = 0; i < sizes.size(); ++i) {
            if (sizes[i] == 0 || sizes[i] > max_width) {
                wonder::detail::fail(ErrorCode::invalid_argument, "MLP width ", i, " is ", sizes[i],
                                     " (need 1 to ", max_width, ")");
            }
        }
        for (const Activation a : {hidden, output}) {
            if (a != Activation::identity && a != Activation::relu && a != Activation::tanh) {
                wonder::detail::fail(ErrorCode::invalid_argument, "unknown MLP activation ",
                                     static_cast<int>(a));
            }
        }
    }
};

//! One affine layer: z = weight a + bias.
struct DenseLayer {
    Eigen::MatrixXd weight;  //!< out x in
    Eigen::VectorXd bias;    //!< out
};

//! What forward() keeps for backward(): every layer's input and pre-activation.
struct MlpCache {
    std::vector<Eigen::MatrixXd> inputs;          //!< a_l, in_l x batch
    std::vector<Eigen::MatrixXd> pre_activation;  //!< z_l, out_l x batch
};

//! Gradients of a loss with respect to every weight and bias (the shapes of the layers).
struct MlpGradients {
    std::vector<DenseLayer> layers;

    //! Sets every entry to zero, keeping the shapes.
    void zero() {
        for (DenseLayer& l : layers) {
            l.weight.setZero();
            l.bias.setZero();
        }
    }
};

namespace detail {

[[nodiscard]] inline Eigen::MatrixXd activate(Activation a, const Eigen::MatrixXd& z) {
    switch (a) {
        case Activation::relu:
            return z.cwiseMax(0.0);
        case Activation::tanh:
            return z.array().tanh().matrix();
        case Activation::identity:
            break;
    }
    return z;
}

//! dL/dz from dL/da for a = act(z).
[[nodiscard]] inline Eigen::MatrixXd activation_backward(Activation a,
                                                         const Eigen::MatrixXd& z,
                                                         const Eigen::MatrixXd& grad) {
    switch (a) {
        case Activation::relu:
            return (z.array() > 0.0).select(grad, 0.0);
        case Activation::tanh: {
            const Eigen::ArrayXXd t = z.array().tanh();
            return (grad.array() * (1.0 - t * t)).matrix();
        }
        case Activation::identity:
            break;
    }
    return grad;
}

//! Throws unless `values` has `expected` entries, all finite: the check of a network's
//! set_parameters; `what` names the network in the message.
inline void check_flat_parameters(const Eigen::VectorXd& values,
                                  std::size_t expected,
                                  const char* what) {
    if (values.size() != static_cast<Eigen::Index>(expected)) {
        wonder::detail::fail(ErrorCode::invalid_argument, what, " has ", expected,
                             " parameters, got ", values.size());
    }
    if (!values.allFinite()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "non-finite ", what, " parameter");
    }
}

}  // namespace detail

//! A fully connected network; copyable value type.
class Mlp {
public:
    Mlp() = default;

    //! A network of the given shape with seeded initial weights.
    Mlp(MlpShape shape, std::uint64_t seed) : shape_(std::move(shape)) {
        shape_.validate();
        Rng rng(seed);
        layers_.resize(shape_.sizes.size() - 1);
        for (std::size_t l = 0; l < layers_.size(); ++l) {
            const std::size_t in = shape_.sizes[l];
            const std::size_t out = shape_.sizes[l + 1];
            const bool relu = activation(l) == Activation::relu;
            const double limit = std::sqrt(6.0 / static_cast<double>(relu ? in : in + out));
            DenseLayer& layer = layers_[l];
            layer.weight.resize(static_cast<Eigen::Index>(out), static_cast<Eigen::Index>(in));
            for (Eigen::Index c = 0; c < layer.weight.cols(); ++c) {
                for (Eigen::Index r = 0; r < layer.weight.rows(); ++r) {
                    layer.weight(r, c) = limit * (2.0 * rng.uniform() - 1.0);
                }
            }
            layer.bias = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(out));
        }
    }

    //! A network with the given shape and layers (e.g. loaded from a file); throws when the
    //! layers do not match the shape or hold non-finite values.
    Mlp(MlpShape shape, std::vector<DenseLayer> layers)
        : shape_(std::move(shape)), layers_(std::move(layers)) {
        shape_.validate();
        if (layers_.size() + 1 != shape_.sizes.size()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MLP has ", layers_.size(),
                                 " layers for a shape of ", shape_.sizes.size(), " widths");
        }
        for (std::size_t l = 0; l < layers_.size(); ++l) {
            const auto out = static_cast<Eigen::Index>(shape_.sizes[l + 1]);
            const auto in = static_cast<Eigen::Index>(shape_.sizes[l]);
            const DenseLayer& layer = layers_[l];
            if (layer.weight.rows() != out || layer.weight.cols() != in ||
                layer.bias.size() != out) {
                wonder::detail::fail(ErrorCode::invalid_argument, "MLP layer ", l, " is ",
                                     layer.weight.rows(), "x", layer.weight.cols(), " with ",
                                     layer.bias.size(), " biases; the shape says ", out, "x", in);
            }
            if (!layer.weight.allFinite() || !layer.bias.allFinite()) {
                wonder::detail::fail(ErrorCode::invalid_argument, "MLP layer ", l,
                                     " holds a non-finite weight or bias");
            }
        }
    }

    [[nodiscard]] const MlpShape& shape() const noexcept { return shape_; }
    [[nodiscard]] std::size_t input_size() const noexcept {
        return shape_.sizes.empty() ? 0 : shape_.sizes.front();
    }
    [[nodiscard]] std::size_t output_size() const noexcept {
        return shape_.sizes.empty() ? 0 : shape_.sizes.back();
    }
    [[nodiscard]] std::span<const DenseLayer> layers() const noexcept { return layers_; }
    [[nodiscard]] std::span<DenseLayer> layers() noexcept { return layers_; }

    //! Number of weights and biases.
    [[nodiscard]] std::size_t parameter_count() const noexcept {
        std::size_t n = 0;
        for (const DenseLayer& l : layers_) {
            n += static_cast<std::size_t>(l.weight.size() + l.bias.size());
        }
        return n;
    }

    //! Outputs (output_size x batch) for inputs x (input_size x batch).
    [[nodiscard]] Eigen::MatrixXd forward(const Eigen::MatrixXd& x) const {
        check_input(x);
        Eigen::MatrixXd a = x;
        for (std::size_t l = 0; l < layers_.size(); ++l) {
            Eigen::MatrixXd z = layers_[l].weight * a;
            z.colwise() += layers_[l].bias;
            a = detail::activate(activation(l), z);
        }
        return a;
    }

    //! forward(x), keeping what backward() needs in `cache`.
    [[nodiscard]] Eigen::MatrixXd forward(const Eigen::MatrixXd& x, MlpCache& cache) const {
        check_input(x);
        cache.inputs.resize(layers_.size());
        cache.pre_activation.resize(layers_.size());
        Eigen::MatrixXd a = x;
        for (std::size_t l = 0; l < layers_.size(); ++l) {
            cache.inputs[l] = a;
            Eigen::MatrixXd& z = cache.pre_activation[l];
            z = layers_[l].weight * a;
            z.colwise() += layers_[l].bias;
            a = detail::activate(activation(l), z);
        }
        return a;
    }

    //! Adds dL/dW and dL/db to `grads` (from zero_gradients(), or accumulating over batches)
    //! given dL/dy for the outputs of the forward pass that filled `cache`; returns dL/dx.
    Eigen::MatrixXd backward(const MlpCache& cache,
                             const Eigen::MatrixXd& grad_output,
                             MlpGradients& grads) const {
        if (cache.inputs.size() != layers_.size() || grads.layers.size() != layers_.size()) {
            wonder::detail::fail(
                ErrorCode::invalid_argument,
                "MLP backward needs the cache of a forward pass of this network and "
                "gradients from zero_gradients()");
        }
        const Eigen::Index batch = cache.inputs.front().cols();
        if (grad_output.rows() != static_cast<Eigen::Index>(output_size()) ||
            grad_output.cols() != batch) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MLP output gradient is ",
                                 grad_output.rows(), "x", grad_output.cols(), ", expected ",
                                 output_size(), "x", batch);
        }
        Eigen::MatrixXd g = grad_output;
        for (std::size_t l = layers_.size(); l-- > 0;) {
            const Eigen::MatrixXd dz =
                detail::activation_backward(activation(l), cache.pre_activation[l], g);
            grads.layers[l].weight.noalias() += dz * cache.inputs[l].transpose();
            grads.layers[l].bias += dz.rowwise().sum();
            g = layers_[l].weight.transpose() * dz;
        }
        return g;
    }

    //! Gradients of this network's shapes, all zero.
    [[nodiscard]] MlpGradients zero_gradients() const {
        MlpGradients g;
        g.layers.reserve(layers_.size());
        for (const DenseLayer& l : layers_) {
            g.layers.push_back({Eigen::MatrixXd::Zero(l.weight.rows(), l.weight.cols()),
                                Eigen::VectorXd::Zero(l.bias.size())});
        }
        return g;
    }

    //! Every weight and bias in one vector (layer by layer, weights column-major, then biases):
    //! the view optimisers and gradient checks work on. gradients_to_vector uses the same order.
    [[nodiscard]] Eigen::VectorXd parameters() const {
        Eigen::VectorXd out(static_cast<Eigen::Index>(parameter_count()));
        Eigen::Index at = 0;
        for (const DenseLayer& l : layers_) {
            out.segment(at, l.weight.size()) = l.weight.reshaped();
            at += l.weight.size();
            out.segment(at, l.bias.size()) = l.bias;
            at += l.bias.size();
        }
        return out;
    }

    //! Sets every weight and bias from a vector in the order of parameters().
    void set_parameters(const Eigen::VectorXd& values) {
        detail::check_flat_parameters(values, parameter_count(), "MLP");
        Eigen::Index at = 0;
        for (DenseLayer& l : layers_) {
            l.weight.reshaped() = values.segment(at, l.weight.size());
            at += l.weight.size();
            l.bias = values.segment(at, l.bias.size());
            at += l.bias.size();
        }
    }

    //! Gradients in the order of parameters().
    [[nodiscard]] static Eigen::VectorXd gradients_to_vector(const MlpGradients& grads) {
        Eigen::Index n = 0;
        for (const DenseLayer& l : grads.layers) {
            n += l.weight.size() + l.bias.size();
        }
        Eigen::VectorXd out(n);
        Eigen::Index at = 0;
        for (const DenseLayer& l : grads.layers) {
            out.segment(at, l.weight.size()) = l.weight.reshaped();
            at += l.weight.size();
            out.segment(at, l.bias.size()) = l.bias;
            at += l.bias.size();
        }
        return out;
    }

private:
    [[nodiscard]] Activation activation(std::size_t layer) const noexcept {
        return layer + 1 == layers_.size() ? shape_.output : shape_.hidden;
    }

    void check_input(const Eigen::MatrixXd& x) const {
        if (layers_.empty()) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "MLP has no layers (default-constructed)");
        }
        if (x.rows() != static_cast<Eigen::Index>(input_size()) || x.cols() == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MLP input is ", x.rows(), "x",
                                 x.cols(), ", expected ", input_size(),
                                 " rows and at least one column");
        }
        if (!x.allFinite()) {
            wonder::detail::fail(ErrorCode::invalid_input, "MLP input holds a non-finite value");
        }
    }

    MlpShape shape_;
    std::vector<DenseLayer> layers_;
};

}  // namespace wonder::nn

#endif  // WONDER_NN_MLP_HPP
