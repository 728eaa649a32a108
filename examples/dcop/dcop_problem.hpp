//! @file dcop_problem.hpp
//! @brief A DCOP in pyDCOP's extensional-constraint YAML, and its adaptor to wonder's
//! Environment and PlanEvaluator concepts: agents are variables, candidates are domain values,
//! the A2A graph is the constraint graph, the base plan is the current assignment, and the
//! balanced score is J = −(total cost) for `objective: min` (J = total for `max`), so a
//! candidate's gain is the drop in cost.
//!
//! Supported YAML (everything else is rejected with an error naming the file and the problem):
//! @code
//! objective: min                   # or max
//! domains:   {colors: {values: [0, 1, 2, 3]}}   # or values: "0 .. 3"
//! variables: {v0: {domain: colors, initial_value: 2}}   # initial_value optional
//! constraints:
//!   c0:
//!     type: extensional
//!     variables: [v0, v1]          # any arity; a single name for a unary constraint
//!     default: 0                   # cost of tuples not listed (0 when absent)
//!     values: {3: "0 1 | 2 2"}     # cost: tuples separated by '|', values by spaces
//! agents: [a0, a1]                 # ignored: one agent per variable
//! @endcode
#ifndef WONDER_EXAMPLES_DCOP_DCOP_PROBLEM_HPP
#define WONDER_EXAMPLES_DCOP_DCOP_PROBLEM_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/observer.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/params.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/negotiation/outcome.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/oracle_model.hpp>

namespace dcop {

//! A value index per variable.
using Assignment = std::vector<std::size_t>;

struct Variable {
    std::string name;
    std::vector<std::string> domain;     ///< the values as written in the file
    std::optional<std::size_t> initial;  ///< `initial_value`, as an index into domain
};

//! An extensional constraint as a dense cost table over its scope (row-major, first variable
//! slowest).
struct Constraint {
    std::string name;
    std::vector<std::size_t> scope;  ///< variable indices, distinct
    std::vector<double> table;

    [[nodiscard]] std::size_t index(const Assignment& assignment,
                                    std::span<const std::size_t> sizes) const {
        std::size_t code = 0;
        for (std::size_t k = 0; k < scope.size(); ++k) {
            code = code * sizes[k] + assignment[scope[k]];
        }
        return code;
    }
};

namespace detail {

[[nodiscard]] inline std::string where(const std::string& source, const YAML::Node& node) {
    const YAML::Mark mark = node.Mark();
    if (mark.line < 0) {
        return source;
    }
    return source + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

template <class... Parts>
[[noreturn]] void fail_at(const std::string& source, const YAML::Node& node, Parts&&... parts) {
    wonder::detail::fail(wonder::ErrorCode::parse_error, where(source, node), ": ",
                         std::forward<Parts>(parts)...);
}

[[nodiscard]] inline std::vector<std::string> split_tokens(const std::string& text) {
    std::istringstream in(text);
    std::vector<std::string> out;
    std::string token;
    while (in >> token) {
        out.push_back(token);
    }
    return out;
}

[[nodiscard]] inline std::string join(const std::vector<std::string>& tokens) {
    std::string out;
    for (const std::string& token : tokens) {
        out += out.empty() ? "" : " ";
        out += token;
    }
    return out;
}

[[nodiscard]] inline double parse_number(const std::string& source,
                                         const YAML::Node& node,
                                         const std::string& what) {
    if (!node.IsScalar()) {
        fail_at(source, node, what, " must be a number");
    }
    const std::string text = node.Scalar();
    const char* begin = text.c_str();
    char* end = nullptr;
    const double value = std::strtod(begin, &end);
    if (end == begin || *end != '\0' || std::isnan(value)) {
        fail_at(source, node, what, " '", text, "' is not a number");
    }
    if (!std::isfinite(value)) {
        // An infinite cost makes every gain against an infeasible base inf − inf = NaN.
        fail_at(source, node, what, " '", text, "' must be finite");
    }
    return value;
}

[[nodiscard]] inline YAML::Node require(const std::string& source,
                                        const YAML::Node& parent,
                                        const char* key,
                                        const std::string& owner) {
    const YAML::Node node = parent[key];
    if (!node) {
        fail_at(source, parent, owner, " has no '", key, "'");
    }
    return node;
}

//! Domain values: a list of scalars, or the range string "lo .. hi" (alone or as a list's
//! only element).
[[nodiscard]] inline std::vector<std::string> parse_domain(const std::string& source,
                                                           const YAML::Node& values,
                                                           const std::string& name) {
    std::vector<std::string> out;
    const auto range = [&](const std::string& text) -> bool {
        const auto dots = text.find("..");
        if (dots == std::string::npos) {
            return false;
        }
        const auto lo_tokens = split_tokens(text.substr(0, dots));
        const auto hi_tokens = split_tokens(text.substr(dots + 2));
        char* end = nullptr;
        if (lo_tokens.size() != 1 || hi_tokens.size() != 1) {
            fail_at(source, values, "domain '", name, "': bad range '", text, "'");
        }
        const long lo = std::strtol(lo_tokens[0].c_str(), &end, 10);
        const bool lo_ok = *end == '\0';
        const long hi = std::strtol(hi_tokens[0].c_str(), &end, 10);
        if (!lo_ok || *end != '\0' || hi < lo || hi - lo > 1'000'000) {
            fail_at(source, values, "domain '", name, "': bad range '", text, "'");
        }
        for (long v = lo; v <= hi; ++v) {
            out.push_back(std::to_string(v));
        }
        return true;
    };
    if (values.IsScalar()) {
        if (!range(values.Scalar())) {
            fail_at(source, values, "domain '", name, "': values must be a list or 'lo .. hi'");
        }
    } else if (values.IsSequence()) {
        if (values.size() == 1 && values[0].IsScalar() && range(values[0].Scalar())) {
            return out;
        }
        for (const YAML::Node& value : values) {
            if (!value.IsScalar()) {
                fail_at(source, value, "domain '", name, "': values must be scalars");
            }
            out.push_back(value.Scalar());
        }
    } else {
        fail_at(source, values, "domain '", name, "': values must be a list or 'lo .. hi'");
    }
    if (out.empty()) {
        fail_at(source, values, "domain '", name, "' is empty");
    }
    for (std::size_t a = 0; a < out.size(); ++a) {
        for (std::size_t b = a + 1; b < out.size(); ++b) {
            if (out[a] == out[b]) {
                fail_at(source, values, "domain '", name, "' lists value '", out[a], "' twice");
            }
        }
    }
    return out;
}

}  // namespace detail

//! Which way the objective goes.
enum class Objective { min, max };

//! What one brute-force pass over every assignment found.
struct ExhaustiveResult {
    double best_cost = 0.0;
    Assignment best;
    std::uint64_t assignments = 0;
};

//! A DCOP: variables with finite domains and extensional constraints whose costs add up.
class Problem {
public:
    //! Parses YAML text; `source` names it in error messages (a file name). Throws
    //! wonder::Error (parse_error) naming the source, line and problem.
    static Problem parse(const std::string& text, const std::string& source) {
        YAML::Node root;
        try {
            root = YAML::Load(text);
        } catch (const YAML::Exception& e) {
            wonder::detail::fail(wonder::ErrorCode::parse_error, source, ":", e.mark.line + 1, ":",
                                 e.mark.column + 1, ": malformed YAML: ", e.msg);
        }
        try {
            return from_yaml(root, source);
        } catch (const YAML::Exception& e) {
            // Whatever the structural checks missed (a map where a scalar belongs, ...).
            wonder::detail::fail(wonder::ErrorCode::parse_error, source, ":", e.mark.line + 1, ":",
                                 e.mark.column + 1, ": ", e.msg);
        }
    }

    //! Reads and parses a file. Throws wonder::Error (io_error) if it cannot be read.
    static Problem load(const std::string& path) {
        std::ifstream in(path, std::ios::binary);
        if (!in) {
            wonder::detail::fail(wonder::ErrorCode::io_error, path, ": cannot open file");
        }
        std::ostringstream text;
        text << in.rdbuf();
        if (in.bad()) {
            wonder::detail::fail(wonder::ErrorCode::io_error, path, ": read failed");
        }
        return parse(text.str(), path);
    }

    [[nodiscard]] const std::string& name() const noexcept { return name_; }
    [[nodiscard]] Objective objective() const noexcept { return objective_; }
    [[nodiscard]] std::size_t variable_count() const noexcept { return variables_.size(); }
    [[nodiscard]] const Variable& variable(std::size_t i) const { return variables_[i]; }
    [[nodiscard]] const std::vector<Constraint>& constraints() const noexcept {
        return constraints_;
    }
    [[nodiscard]] std::size_t domain_size(std::size_t i) const {
        return variables_[i].domain.size();
    }

    //! Index of a variable by name.
    [[nodiscard]] std::optional<std::size_t> index_of(const std::string& variable_name) const {
        for (std::size_t i = 0; i < variables_.size(); ++i) {
            if (variables_[i].name == variable_name) {
                return i;
            }
        }
        return std::nullopt;
    }

    //! The constraint graph: variables sharing a constraint, sorted, without self-loops.
    [[nodiscard]] const std::vector<std::vector<std::size_t>>& neighbours() const noexcept {
        return neighbours_;
    }

    //! Throws wonder::Error (invalid_input) unless `assignment` gives every variable a value of
    //! its domain.
    void check(const Assignment& assignment) const {
        if (assignment.size() != variables_.size()) {
            wonder::detail::fail(wonder::ErrorCode::invalid_input, "assignment has ",
                                 assignment.size(), " values for ", variables_.size(),
                                 " variables");
        }
        for (std::size_t i = 0; i < assignment.size(); ++i) {
            if (assignment[i] >= variables_[i].domain.size()) {
                wonder::detail::fail(wonder::ErrorCode::invalid_input, "variable ",
                                     variables_[i].name, ": value index ", assignment[i],
                                     " is outside its domain of ", variables_[i].domain.size());
            }
        }
    }

    //! Sum of every constraint's cost (or utility, for `objective: max`).
    [[nodiscard]] double cost(const Assignment& assignment) const {
        double total = 0.0;
        for (std::size_t c = 0; c < constraints_.size(); ++c) {
            total += constraint_cost(c, assignment);
        }
        return total;
    }

    //! Cost of constraint c under `assignment`.
    [[nodiscard]] double constraint_cost(std::size_t c, const Assignment& assignment) const {
        const Constraint& constraint = constraints_[c];
        return constraint.table[constraint.index(assignment, sizes_[c])];
    }

    //! Sum over the constraints that involve variable i.
    [[nodiscard]] double local_cost(std::size_t i, const Assignment& assignment) const {
        double total = 0.0;
        for (const std::size_t c : touching_[i]) {
            total += constraint_cost(c, assignment);
        }
        return total;
    }

    //! True when `a` is strictly better than `b` under the objective.
    [[nodiscard]] bool better(double a, double b) const noexcept {
        return objective_ == Objective::min ? a < b : a > b;
    }

    //! 1-optimality: no change of a single variable's value improves the objective.
    [[nodiscard]] bool is_one_optimal(const Assignment& assignment) const {
        Assignment probe = assignment;
        for (std::size_t i = 0; i < variables_.size(); ++i) {
            const double here = local_cost(i, assignment);
            for (std::size_t v = 0; v < variables_[i].domain.size(); ++v) {
                probe[i] = v;
                if (better(local_cost(i, probe), here)) {
                    return false;
                }
            }
            probe[i] = assignment[i];
        }
        return true;
    }

    //! The starting assignment: `initial_value` where given, else value 0; with a seed, a
    //! uniformly random value per variable instead (drawn in variable order from wonder::Rng).
    [[nodiscard]] Assignment initial_assignment(std::optional<std::uint64_t> seed = {}) const {
        Assignment out(variables_.size(), 0);
        wonder::Rng rng(seed.value_or(0));
        for (std::size_t i = 0; i < variables_.size(); ++i) {
            if (seed) {
                out[i] = static_cast<std::size_t>(rng.below(variables_[i].domain.size()));
            } else {
                out[i] = variables_[i].initial.value_or(0);
            }
        }
        return out;
    }

    //! The optimum by enumerating every assignment (odometer order; the first best found wins).
    //! Costs are updated incrementally per changed variable and the winner's cost recomputed
    //! from scratch. Throws wonder::Error if there are more than `limit` assignments.
    [[nodiscard]] ExhaustiveResult exhaustive_optimum(std::uint64_t limit = 100'000'000) const {
        std::uint64_t total = 1;
        for (const Variable& variable : variables_) {
            if (total > limit / variable.domain.size()) {
                wonder::detail::fail(wonder::ErrorCode::invalid_argument,
                                     "exhaustive search over more than ", limit,
                                     " assignments refused");
            }
            total *= variable.domain.size();
        }
        Assignment current(variables_.size(), 0);
        double cost_now = cost(current);
        ExhaustiveResult result{cost_now, current, 0};
        for (std::uint64_t step = 0; step < total; ++step) {
            ++result.assignments;
            if (better(cost_now, result.best_cost)) {
                result.best_cost = cost_now;
                result.best = current;
            }
            for (std::size_t i = 0; i < current.size(); ++i) {
                const std::size_t next = (current[i] + 1) % variables_[i].domain.size();
                cost_now -= local_cost(i, current);
                current[i] = next;
                cost_now += local_cost(i, current);
                if (next != 0) {
                    break;
                }
            }
        }
        result.best_cost = cost(result.best);
        return result;
    }

private:
    static Problem from_yaml(const YAML::Node& root, const std::string& source) {
        using detail::fail_at;
        using detail::require;
        if (!root.IsMap()) {
            fail_at(source, root,
                    "the document must be a map with domains, variables and "
                    "constraints");
        }
        Problem problem;
        if (const YAML::Node name = root["name"]; name && name.IsScalar()) {
            problem.name_ = name.Scalar();
        }
        const YAML::Node objective = require(source, root, "objective", "the document");
        if (!objective.IsScalar() || (objective.Scalar() != "min" && objective.Scalar() != "max")) {
            fail_at(source, objective, "objective must be 'min' or 'max'");
        }
        problem.objective_ = objective.Scalar() == "min" ? Objective::min : Objective::max;

        const YAML::Node domains = require(source, root, "domains", "the document");
        if (!domains.IsMap()) {
            fail_at(source, domains, "'domains' must be a map");
        }
        std::map<std::string, std::vector<std::string>> domain_values;
        for (const auto& entry : domains) {
            const std::string domain_name = entry.first.as<std::string>();
            if (!entry.second.IsMap()) {
                fail_at(source, entry.second, "domain '", domain_name, "' must be a map");
            }
            domain_values[domain_name] = detail::parse_domain(
                source, require(source, entry.second, "values", "domain '" + domain_name + "'"),
                domain_name);
        }

        const YAML::Node variables = require(source, root, "variables", "the document");
        if (!variables.IsMap() || variables.size() == 0) {
            fail_at(source, variables, "'variables' must be a non-empty map");
        }
        for (const auto& entry : variables) {
            Variable variable;
            variable.name = entry.first.as<std::string>();
            const std::string owner = "variable '" + variable.name + "'";
            if (!entry.second.IsMap()) {
                fail_at(source, entry.second, owner, " must be a map with a domain");
            }
            const YAML::Node domain = require(source, entry.second, "domain", owner);
            if (!domain.IsScalar()) {
                fail_at(source, domain, owner, ": domain must be a domain name");
            }
            const auto found = domain_values.find(domain.Scalar());
            if (found == domain_values.end()) {
                fail_at(source, domain, owner, " uses unknown domain '", domain.Scalar(), "'");
            }
            variable.domain = found->second;
            if (entry.second["cost_function"]) {
                fail_at(source, entry.second["cost_function"], owner,
                        ": cost_function (intentional unary costs) is not supported");
            }
            if (const YAML::Node initial = entry.second["initial_value"]) {
                if (!initial.IsScalar()) {
                    fail_at(source, initial, owner, ": initial_value must be a value");
                }
                const auto at =
                    std::find(variable.domain.begin(), variable.domain.end(), initial.Scalar());
                if (at == variable.domain.end()) {
                    fail_at(source, initial, owner, ": initial_value '", initial.Scalar(),
                            "' is not in domain '", domain.Scalar(), "'");
                }
                variable.initial = static_cast<std::size_t>(at - variable.domain.begin());
            }
            if (problem.index_of(variable.name)) {
                fail_at(source, entry.first, owner, " is declared twice");
            }
            problem.variables_.push_back(std::move(variable));
        }

        const YAML::Node constraints = root["constraints"];
        if (constraints && !constraints.IsMap()) {
            fail_at(source, constraints, "'constraints' must be a map");
        }
        if (constraints) {
            for (const auto& entry : constraints) {
                problem.add_constraint(source, entry.first.as<std::string>(), entry.second);
            }
        }
        problem.build_graph();
        return problem;
    }

    void add_constraint(const std::string& source,
                        const std::string& constraint_name,
                        const YAML::Node& node) {
        using detail::fail_at;
        const std::string owner = "constraint '" + constraint_name + "'";
        if (!node.IsMap()) {
            fail_at(source, node, owner, " must be a map");
        }
        const YAML::Node type = detail::require(source, node, "type", owner);
        if (!type.IsScalar() || type.Scalar() != "extensional") {
            fail_at(source, type, owner, ": only type 'extensional' is supported (got '",
                    type.IsScalar() ? type.Scalar() : std::string("?"), "')");
        }
        Constraint constraint;
        constraint.name = constraint_name;
        const YAML::Node scope = detail::require(source, node, "variables", owner);
        std::vector<YAML::Node> names;
        if (scope.IsScalar()) {
            names.push_back(scope);
        } else if (scope.IsSequence()) {
            for (const YAML::Node& name : scope) {
                names.push_back(name);
            }
        } else {
            fail_at(source, scope, owner, ": variables must be a name or a list of names");
        }
        if (names.empty()) {
            fail_at(source, scope, owner, " has no variables");
        }
        std::vector<std::size_t> sizes;
        std::size_t cells = 1;
        for (const YAML::Node& name : names) {
            if (!name.IsScalar()) {
                fail_at(source, name, owner, ": variable names must be scalars");
            }
            const auto index = index_of(name.Scalar());
            if (!index) {
                fail_at(source, name, owner, " names unknown variable '", name.Scalar(), "'");
            }
            if (std::find(constraint.scope.begin(), constraint.scope.end(), *index) !=
                constraint.scope.end()) {
                fail_at(source, name, owner, " lists variable '", name.Scalar(), "' twice");
            }
            constraint.scope.push_back(*index);
            sizes.push_back(variables_[*index].domain.size());
            if (cells > 10'000'000 / sizes.back()) {
                fail_at(source, scope, owner, ": cost table larger than 10^7 entries");
            }
            cells *= sizes.back();
        }
        double default_cost = 0.0;
        if (const YAML::Node fallback = node["default"]) {
            default_cost = detail::parse_number(source, fallback, owner + ": default");
        }
        constraint.table.assign(cells, default_cost);
        std::vector<bool> listed(cells, false);
        const YAML::Node values = detail::require(source, node, "values", owner);
        if (!values.IsMap()) {
            fail_at(source, values, owner, ": values must map costs to \"a b | c d\" tuples");
        }
        for (const auto& entry : values) {
            const double cost_value = detail::parse_number(source, entry.first, owner + ": cost");
            if (!entry.second.IsScalar()) {
                fail_at(source, entry.second, owner, ": the tuples of cost ", entry.first.Scalar(),
                        " must be a string like \"a b | c d\"");
            }
            const std::string tuples = entry.second.Scalar();
            std::size_t start = 0;
            while (start <= tuples.size()) {
                const std::size_t bar = std::min(tuples.find('|', start), tuples.size());
                const auto tokens = detail::split_tokens(tuples.substr(start, bar - start));
                start = bar + 1;
                if (tokens.size() != constraint.scope.size()) {
                    fail_at(source, entry.second, owner, ": tuple '", detail::join(tokens),
                            "' of cost ", entry.first.Scalar(), " has ", tokens.size(),
                            " values for ", constraint.scope.size(), " variables");
                }
                std::size_t code = 0;
                for (std::size_t k = 0; k < tokens.size(); ++k) {
                    const Variable& variable = variables_[constraint.scope[k]];
                    const auto at =
                        std::find(variable.domain.begin(), variable.domain.end(), tokens[k]);
                    if (at == variable.domain.end()) {
                        fail_at(source, entry.second, owner, ": value '", tokens[k],
                                "' is outside the domain of variable '", variable.name, "'");
                    }
                    code = code * sizes[k] + static_cast<std::size_t>(at - variable.domain.begin());
                }
                if (listed[code]) {
                    fail_at(source, entry.second, owner, ": tuple '", detail::join(tokens),
                            "' is listed twice");
                }
                listed[code] = true;
                constraint.table[code] = cost_value;
            }
        }
        constraints_.push_back(std::move(constraint));
        sizes_.push_back(std::move(sizes));
    }

    void build_graph() {
        const std::size_t n = variables_.size();
        neighbours_.assign(n, {});
        touching_.assign(n, {});
        for (std::size_t c = 0; c < constraints_.size(); ++c) {
            for (const std::size_t a : constraints_[c].scope) {
                touching_[a].push_back(c);
                for (const std::size_t b : constraints_[c].scope) {
                    if (a != b) {
                        neighbours_[a].push_back(b);
                    }
                }
            }
        }
        for (auto& list : neighbours_) {
            std::sort(list.begin(), list.end());
            list.erase(std::unique(list.begin(), list.end()), list.end());
        }
    }

    std::string name_;
    Objective objective_ = Objective::min;
    std::vector<Variable> variables_;
    std::vector<Constraint> constraints_;
    std::vector<std::vector<std::size_t>> sizes_;  ///< domain sizes of each constraint's scope
    std::vector<std::vector<std::size_t>> neighbours_;
    std::vector<std::vector<std::size_t>> touching_;  ///< constraints of each variable
};

//! The DCOP as a wonder Environment and PlanEvaluator. An agent without a choice in a plan
//! keeps its value of the current assignment: the current assignment is the base plan.
class DcopEnvironment {
public:
    using Trajectory = std::uint32_t;  ///< the value index

    DcopEnvironment(const Problem& problem, Assignment current) : problem_(&problem) {
        problem.check(current);
        current_ = std::move(current);
        const std::size_t n = problem.variable_count();
        candidates_.resize(n);
        neighbours_.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t v = 0; v < problem.domain_size(i); ++v) {
                candidates_[i].push_back(static_cast<Trajectory>(v));
            }
            for (const std::size_t j : problem.neighbours()[i]) {
                neighbours_[i].push_back(wonder::agent_at(j));
            }
        }
    }

    [[nodiscard]] std::size_t agent_count() const noexcept { return candidates_.size(); }
    [[nodiscard]] const std::vector<Trajectory>& candidates(wonder::AgentId agent) const {
        return candidates_[agent.index()];
    }
    [[nodiscard]] const std::vector<wonder::AgentId>& neighbours(wonder::AgentId agent) const {
        return neighbours_[agent.index()];
    }

    //! The current assignment with the plan's choices applied.
    [[nodiscard]] Assignment apply(const wonder::JointPlan& plan) const {
        Assignment out = current_;
        for (std::size_t i = 0; i < out.size(); ++i) {
            if (const auto choice = plan.choice(wonder::agent_at(i))) {
                out[i] = choice->index();
            }
        }
        return out;
    }

    //! J = −cost (min) or utility (max); the metric vector is the single raw cost.
    [[nodiscard]] wonder::PlanValue evaluate(const wonder::JointPlan& plan) const {
        const double cost = problem_->cost(apply(plan));
        const double score = problem_->objective() == Objective::min ? -cost : cost;
        return wonder::PlanValue{score, 1.0, {score}};
    }

    [[nodiscard]] const Assignment& current() const noexcept { return current_; }
    void set_current(Assignment assignment) {
        problem_->check(assignment);
        current_ = std::move(assignment);
    }
    [[nodiscard]] const Problem& problem() const noexcept { return *problem_; }

private:
    const Problem* problem_;
    Assignment current_;
    std::vector<std::vector<Trajectory>> candidates_;
    std::vector<std::vector<wonder::AgentId>> neighbours_;
};

static_assert(wonder::Environment<DcopEnvironment>);
static_assert(wonder::PlanEvaluator<const DcopEnvironment>);

//! How to run the solver.
struct SolveOptions {
    wonder::NegotiationParams params{3, 2, 3, wonder::Fallback::keep_base, 0};
    std::size_t max_negotiations = 100;  ///< cap on repeated negotiations
};

//! What the repeated negotiation did.
struct SolveResult {
    Assignment initial;
    Assignment final;
    double initial_cost = 0.0;
    double final_cost = 0.0;
    std::size_t negotiations = 0;  ///< negotiations run (the last one may commit nothing)
    std::size_t rounds = 0;        ///< negotiation rounds over all negotiations
    std::size_t commits = 0;
    bool fixed_point = false;  ///< the last negotiation committed nothing
    //! Cost before the first round and after every negotiation round, in order.
    std::vector<double> round_costs;
    wonder::Traffic traffic;  ///< everything sent, over all negotiations
};

//! Runs wonder::negotiate with the oracle model and the greedy policy repeatedly, each
//! negotiation's plan becoming the next base, until a negotiation commits nothing or
//! `options.max_negotiations` ran.
[[nodiscard]] inline SolveResult solve(const Problem& problem,
                                       const Assignment& initial,
                                       const SolveOptions& options = {}) {
    using Trajectory = DcopEnvironment::Trajectory;
    DcopEnvironment env(problem, initial);
    SolveResult result;
    result.initial = initial;
    result.initial_cost = problem.cost(initial);
    result.round_costs.push_back(result.initial_cost);
    const wonder::reference::GreedyPolicy policy;
    for (std::size_t n = 0; n < options.max_negotiations; ++n) {
        const wonder::reference::OracleModel model(env);
        wonder::RecordingObserver<Trajectory> observer;
        const auto outcome = wonder::negotiate(env, model, policy, options.params, observer);
        ++result.negotiations;
        result.rounds += outcome.rounds_run;
        result.commits += outcome.commits.size();
        result.traffic += outcome.traffic;
        Assignment state = env.current();
        for (const auto& round : observer.rounds) {
            for (const auto& commit : round.commits) {
                state[commit.agent.index()] = commit.candidate.index();
            }
            result.round_costs.push_back(problem.cost(state));
        }
        env.set_current(env.apply(outcome.plan));
        if (outcome.commits.empty()) {
            result.fixed_point = true;
            break;
        }
    }
    result.final = env.current();
    result.final_cost = problem.cost(result.final);
    return result;
}

}  // namespace dcop

#endif  // WONDER_EXAMPLES_DCOP_DCOP_PROBLEM_HPP
