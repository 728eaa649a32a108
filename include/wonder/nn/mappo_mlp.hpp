//! @file mappo_mlp.hpp
//! @brief The actor and critic network of MAPPO (Yu et al. 2022, `yu2022surprising`) as the
//! reference implementation marlbenchmark/on-policy builds it by default: its MLPBase (input
//! layer normalisation, then hidden layers Linear -> ReLU -> LayerNorm of 64 units) followed by
//! an output Linear, with orthogonal initialisation. Issue 13's MAPPO baseline trains one for the
//! actor (one logit per feasible candidate, docs/learning.md "MAPPO") and one for the critic.
//!
//! Layout as in mlp.hpp: one column per sample. For input x,
//!   a_0 = LN_in(x); z_l = W_l a_l + b_l, a_{l+1} = LN_l(relu(z_l)) for l < L; y = W_o a_L + b_o.
//! on-policy's defaults (onpolicy/config.py): hidden_size 64, layer_N 1 (MLPLayer's fc1 plus
//! layer_N more, so two hidden layers), use_ReLU, use_feature_normalization, use_orthogonal.
//! Initialisation (onpolicy/algorithms/utils/util.py `init`, PyTorch's nn.init.orthogonal_):
//! every weight matrix is gain times an orthogonal matrix, the Q of the QR decomposition of a
//! seeded standard Gaussian matrix with the signs of diag(R) folded into Q; gain sqrt(2) (the
//! ReLU gain) on the hidden layers, 0.01 on the actor's output layer (Categorical, --gain) and 1
//! on the critic's (v_out); biases 0, layer norms gain 1 and bias 0.
//!
//! Backward is derived by hand (layer_norm.hpp for the normalisations, mlp.hpp's rules for the
//! affine layers); tests/nn/mappo_mlp.test.cpp checks every parameter's and the input's gradient
//! against central finite differences. parameters() / set_parameters() / gradients_to_vector()
//! give the flat view Adam (adam.hpp) steps on, in one order, as Mlp does.
#ifndef WONDER_NN_MAPPO_MLP_HPP
#define WONDER_NN_MAPPO_MLP_HPP

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/QR>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/layer_norm.hpp>
#include <wonder/nn/mlp.hpp>

namespace wonder::nn {

namespace detail {
//! A standard normal draw (Box-Muller; 1 - u keeps the logarithm's argument in (0, 1]).
[[nodiscard]] inline double standard_normal(Rng& rng) noexcept {
    const double u1 = 1.0 - rng.uniform();
    const double u2 = rng.uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}
}  // namespace detail

//! A rows x cols matrix, gain times orthogonal, as PyTorch's nn.init.orthogonal_ draws it: a
//! Gaussian matrix of the tall orientation (max x min), its QR decomposition, Q's columns
//! multiplied by the signs of R's diagonal (so Q is uniformly distributed), transposed back
//! when rows < cols. Then W^T W = gain^2 I when rows >= cols and W W^T = gain^2 I otherwise.
[[nodiscard]] inline Eigen::MatrixXd orthogonal_matrix(Eigen::Index rows,
                                                       Eigen::Index cols,
                                                       double gain,
                                                       Rng& rng) {
    if (rows <= 0 || cols <= 0 || !std::isfinite(gain)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "orthogonal matrix of ", rows, "x", cols,
                             " with gain ", gain, " (need positive sizes and a finite gain)");
    }
    const bool wide = rows < cols;
    const Eigen::Index tall = wide ? cols : rows;
    const Eigen::Index thin = wide ? rows : cols;
    Eigen::MatrixXd g(tall, thin);
    for (Eigen::Index c = 0; c < thin; ++c) {
        for (Eigen::Index r = 0; r < tall; ++r) {
            g(r, c) = detail::standard_normal(rng);
        }
    }
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
    Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(tall, thin);
    for (Eigen::Index c = 0; c < thin; ++c) {
        if (qr.matrixQR()(c, c) < 0.0) {
            q.col(c) = -q.col(c);
        }
    }
    q *= gain;
    if (wide) {
        return q.transpose();
    }
    return q;
}

//! Widths and output gain of a MappoMlp; the defaults are on-policy's.
struct MappoMlpShape {
    std::size_t input = 0;          //!< features of a sample
    std::size_t hidden = 64;        //!< hidden_size
    std::size_t hidden_layers = 2;  //!< 1 + layer_N
    std::size_t output = 1;         //!< one logit per candidate, or the value
    double output_gain = 0.01;      //!< orthogonal gain of the output layer

    //! The ReLU gain of PyTorch's nn.init.calculate_gain, on every hidden layer.
    static constexpr double hidden_gain = std::numbers::sqrt2;
    static constexpr double actor_output_gain = 0.01;  //!< on-policy --gain
    static constexpr double critic_output_gain = 1.0;  //!< R_Critic's v_out: init_ without gain

    //! The actor of on-policy over `input` features.
    [[nodiscard]] static MappoMlpShape actor(std::size_t input, std::size_t output = 1) {
        return {input, 64, 2, output, actor_output_gain};
    }
    //! The critic of on-policy over `input` features (one value).
    [[nodiscard]] static MappoMlpShape critic(std::size_t input) {
        return {input, 64, 2, 1, critic_output_gain};
    }

    //! Throws wonder::Error naming the problem.
    void validate() const {
        for (const auto& [name, width] : {std::pair{"input", input}, std::pair{"hidden", hidden},
                                          std::pair{"output", output}}) {
            if (width == 0 || width > MlpShape::max_width) {
                wonder::detail::fail(ErrorCode::invalid_argument, "MAPPO MLP ", name, " width is ",
                                     width, " (need 1 to ", MlpShape::max_width, ")");
            }
        }
        if (hidden_layers == 0 || hidden_layers > 64) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MAPPO MLP with ", hidden_layers,
                                 " hidden layers (need 1 to 64)");
        }
        if (!(output_gain > 0.0) || !std::isfinite(output_gain)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MAPPO MLP output gain ", output_gain,
                                 " (need a positive finite value)");
        }
    }
};

//! Every parameter of a MappoMlp. The same type, zeroed, holds the gradients (as DenseLayer
//! does for Mlp).
struct MappoMlpParameters {
    LayerNorm input_norm;                //!< feature_norm
    std::vector<DenseLayer> hidden;      //!< W_l, b_l
    std::vector<LayerNorm> hidden_norm;  //!< LN_l after each hidden ReLU
    DenseLayer output;                   //!< W_o, b_o

    //! Calls f on every parameter block in the flat order: the input norm's gain and bias, then
    //! per hidden layer its weights (column-major), biases, norm gain and norm bias, then the
    //! output weights and biases. `self` is a (const) MappoMlpParameters.
    template <class Self, class F>
    static void for_each_block(Self& self, F&& f) {
        f(self.input_norm.gain);
        f(self.input_norm.bias);
        for (std::size_t l = 0; l < self.hidden.size(); ++l) {
            f(self.hidden[l].weight);
            f(self.hidden[l].bias);
            f(self.hidden_norm[l].gain);
            f(self.hidden_norm[l].bias);
        }
        f(self.output.weight);
        f(self.output.bias);
    }

    //! Number of scalars.
    [[nodiscard]] std::size_t size() const {
        std::size_t n = 0;
        for_each_block(*this, [&](const auto& b) { n += static_cast<std::size_t>(b.size()); });
        return n;
    }

    //! Every entry set to zero, shapes kept.
    void zero() {
        for_each_block(*this, [](auto& b) { b.setZero(); });
    }

    //! The blocks in one vector, in for_each_block's order.
    [[nodiscard]] Eigen::VectorXd to_vector() const {
        Eigen::VectorXd out(static_cast<Eigen::Index>(size()));
        Eigen::Index at = 0;
        for_each_block(*this, [&](const auto& b) {
            out.segment(at, b.size()) = b.reshaped();
            at += b.size();
        });
        return out;
    }

    //! Sets the blocks from a vector in for_each_block's order; throws on a wrong length or a
    //! non-finite value.
    void assign(const Eigen::VectorXd& values) {
        detail::check_flat_parameters(values, size(), "MAPPO MLP");
        Eigen::Index at = 0;
        for_each_block(*this, [&](auto& b) {
            b.reshaped() = values.segment(at, b.size());
            at += b.size();
        });
    }
};

//! Gradients of a MappoMlp, in the shapes of its parameters.
using MappoMlpGradients = MappoMlpParameters;

//! What MappoMlp::forward keeps for backward.
struct MappoMlpCache {
    LayerNormCache input_norm;
    std::vector<Eigen::MatrixXd> inputs;          //!< a_l, the input of hidden layer l
    std::vector<Eigen::MatrixXd> pre_activation;  //!< z_l
    std::vector<LayerNormCache> norms;            //!< of LN_l
    Eigen::MatrixXd output_input;                 //!< a_L
};

//! MAPPO's network (file comment); a copyable value type.
class MappoMlp {
public:
    MappoMlp() = default;

    //! A network of the given shape, orthogonally initialised from `seed` (each layer from its
    //! own derived seed).
    MappoMlp(MappoMlpShape shape, std::uint64_t seed) : shape_(shape) {
        shape_.validate();
        const auto hidden = static_cast<Eigen::Index>(shape_.hidden);
        p_.input_norm = LayerNorm::identity(shape_.input);
        Eigen::Index in = static_cast<Eigen::Index>(shape_.input);
        for (std::size_t l = 0; l < shape_.hidden_layers; ++l) {
            Rng rng(derive_seed(seed, l));
            p_.hidden.push_back({orthogonal_matrix(hidden, in, MappoMlpShape::hidden_gain, rng),
                                 Eigen::VectorXd::Zero(hidden)});
            p_.hidden_norm.push_back(LayerNorm::identity(shape_.hidden));
            in = hidden;
        }
        Rng rng(derive_seed(seed, shape_.hidden_layers));
        const auto out = static_cast<Eigen::Index>(shape_.output);
        p_.output = {orthogonal_matrix(out, in, shape_.output_gain, rng),
                     Eigen::VectorXd::Zero(out)};
    }

    //! A network with the given shape and parameters (e.g. loaded from a file); throws when they
    //! do not match or hold non-finite values.
    MappoMlp(MappoMlpShape shape, MappoMlpParameters parameters)
        : shape_(shape), p_(std::move(parameters)) {
        shape_.validate();
        const auto hidden = static_cast<Eigen::Index>(shape_.hidden);
        const auto dense_fits = [](const DenseLayer& d, Eigen::Index out, Eigen::Index in) {
            return d.weight.rows() == out && d.weight.cols() == in && d.bias.size() == out;
        };
        const auto norm_fits = [](const LayerNorm& n, Eigen::Index size) {
            return n.gain.size() == size && n.bias.size() == size;
        };
        bool fits = p_.hidden.size() == shape_.hidden_layers &&
                    p_.hidden_norm.size() == shape_.hidden_layers &&
                    norm_fits(p_.input_norm, static_cast<Eigen::Index>(shape_.input)) &&
                    dense_fits(p_.output, static_cast<Eigen::Index>(shape_.output), hidden);
        for (std::size_t l = 0; fits && l < shape_.hidden_layers; ++l) {
            const Eigen::Index in = l == 0 ? static_cast<Eigen::Index>(shape_.input) : hidden;
            fits = dense_fits(p_.hidden[l], hidden, in) && norm_fits(p_.hidden_norm[l], hidden);
        }
        if (!fits) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "MAPPO MLP parameters do not match the shape ", shape_.input,
                                 " -> ", shape_.hidden_layers, " x ", shape_.hidden, " -> ",
                                 shape_.output);
        }
        if (!p_.to_vector().allFinite()) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "MAPPO MLP parameters hold a non-finite value");
        }
    }

    [[nodiscard]] const MappoMlpShape& shape() const noexcept { return shape_; }
    [[nodiscard]] const MappoMlpParameters& params() const noexcept { return p_; }
    [[nodiscard]] std::size_t parameter_count() const { return p_.size(); }

    //! Outputs (output x batch) for inputs x (input x batch).
    [[nodiscard]] Eigen::MatrixXd forward(const Eigen::MatrixXd& x) const {
        MappoMlpCache cache;
        return forward(x, cache);
    }

    //! forward(x), keeping what backward() needs in `cache`.
    [[nodiscard]] Eigen::MatrixXd forward(const Eigen::MatrixXd& x, MappoMlpCache& cache) const {
        check_input(x);
        const std::size_t layers = p_.hidden.size();
        cache.inputs.resize(layers);
        cache.pre_activation.resize(layers);
        cache.norms.resize(layers);
        Eigen::MatrixXd a = p_.input_norm.forward(x, cache.input_norm);
        for (std::size_t l = 0; l < layers; ++l) {
            cache.inputs[l] = std::move(a);
            Eigen::MatrixXd& z = cache.pre_activation[l];
            z = p_.hidden[l].weight * cache.inputs[l];
            z.colwise() += p_.hidden[l].bias;
            a = p_.hidden_norm[l].forward(z.cwiseMax(0.0), cache.norms[l]);
        }
        cache.output_input = std::move(a);
        Eigen::MatrixXd y = p_.output.weight * cache.output_input;
        y.colwise() += p_.output.bias;
        return y;
    }

    //! Adds the gradient of every parameter to `grads` (from zero_gradients(), or accumulating)
    //! given dL/dy for the outputs of the forward pass that filled `cache`; returns dL/dx.
    Eigen::MatrixXd backward(const MappoMlpCache& cache,
                             const Eigen::MatrixXd& grad_output,
                             MappoMlpGradients& grads) const {
        const std::size_t layers = p_.hidden.size();
        if (cache.inputs.size() != layers || grads.hidden.size() != layers ||
            grads.hidden_norm.size() != layers) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "MAPPO MLP backward needs the cache of a forward pass of this "
                                 "network and gradients from zero_gradients()");
        }
        const Eigen::Index batch = cache.output_input.cols();
        if (grad_output.rows() != static_cast<Eigen::Index>(shape_.output) ||
            grad_output.cols() != batch) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MAPPO MLP output gradient is ",
                                 grad_output.rows(), "x", grad_output.cols(), ", expected ",
                                 shape_.output, "x", batch);
        }
        grads.output.weight.noalias() += grad_output * cache.output_input.transpose();
        grads.output.bias += grad_output.rowwise().sum();
        Eigen::MatrixXd g = p_.output.weight.transpose() * grad_output;
        for (std::size_t l = layers; l-- > 0;) {
            const Eigen::MatrixXd d_relu =
                p_.hidden_norm[l].backward(cache.norms[l], g, grads.hidden_norm[l]);
            const Eigen::MatrixXd dz = (cache.pre_activation[l].array() > 0.0).select(d_relu, 0.0);
            grads.hidden[l].weight.noalias() += dz * cache.inputs[l].transpose();
            grads.hidden[l].bias += dz.rowwise().sum();
            g = p_.hidden[l].weight.transpose() * dz;
        }
        return p_.input_norm.backward(cache.input_norm, g, grads.input_norm);
    }

    //! Gradients of this network's shapes, all zero.
    [[nodiscard]] MappoMlpGradients zero_gradients() const {
        MappoMlpGradients g = p_;
        g.zero();
        return g;
    }

    //! Every parameter in one vector (MappoMlpParameters::for_each_block's order): what Adam
    //! steps on. gradients_to_vector uses the same order.
    [[nodiscard]] Eigen::VectorXd parameters() const { return p_.to_vector(); }

    //! Sets every parameter from a vector in the order of parameters().
    void set_parameters(const Eigen::VectorXd& values) { p_.assign(values); }

    //! Gradients in the order of parameters().
    [[nodiscard]] static Eigen::VectorXd gradients_to_vector(const MappoMlpGradients& grads) {
        return grads.to_vector();
    }

private:
    void check_input(const Eigen::MatrixXd& x) const {
        if (p_.hidden.empty()) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "MAPPO MLP has no layers (default-constructed)");
        }
        if (x.rows() != static_cast<Eigen::Index>(shape_.input) || x.cols() == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MAPPO MLP input is ", x.rows(), "x",
                                 x.cols(), ", expected ", shape_.input,
                                 " rows and at least one column");
        }
        if (!x.allFinite()) {
            wonder::detail::fail(ErrorCode::invalid_input,
                                 "MAPPO MLP input holds a non-finite value");
        }
    }

    MappoMlpShape shape_;
    MappoMlpParameters p_;
};

}  // namespace wonder::nn

#endif  // WONDER_NN_MAPPO_MLP_HPP
