// Time-against-error sweeps for pelt-bench: the points of a sweep, their Pareto front, and the three
// outputs every sweep case writes (a CSV for scripts/plot_tradeoffs.py, a markdown table, and one line
// per default saying whether it is on the front). Shared by the bake sweeps (tradeoff_bake_cases.h) and
// any later sweep: a case fills a vector of points, calls mark_pareto, then writes.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

namespace pelt::bench {

// One measured setting of a sweep. Lower is better on both axes.
struct TradeoffPoint {
    std::string series; // the curve it belongs to ("fibonacci", "refined"): one marker and line per series
    std::string label;  // the setting within the series ("N=512"), shown beside the point
    double time_ms = 0.0;
    double error = 0.0;
    bool is_default = false; // the setting the project ships
    bool pareto = false;     // set by mark_pareto
    // Further columns, (name, value) in the order they should appear; a name missing from some points
    // leaves their cell empty. Values are written as given (format numbers before adding them).
    std::vector<std::pair<std::string, std::string>> extra;
};

// Sets `pareto` on every point: a point is on the front when no other point of the vector (all series
// together) has time_ms <= and error <= with at least one strictly less. Two points with equal time and
// error are both on the front. A point with a non-finite time or error is never on the front and
// dominates nothing.
void mark_pareto(std::vector<TradeoffPoint>& points);

// Writes the points as CSV, one row each in order, header
//   series,label,<time_name>,<error_name>,default,pareto,<extra names in first-seen order...>
// default and pareto as 1/0, numbers as the shortest decimal that reads back as the same double, fields
// with a comma, quote or newline quoted (RFC 4180). Written to a temporary beside `path` and renamed, so a
// failure leaves no partial file; throws pelt::Error naming the file.
void write_tradeoff_csv(const std::filesystem::path& path, const std::vector<TradeoffPoint>& points,
                        const std::string& time_name, const std::string& error_name);

// The points as a markdown table (one row each, in order): series, setting, time, error, the extra
// columns, and "front" ("yes" or empty). The default points' setting, time and error are in bold.
std::string tradeoff_markdown(const std::vector<TradeoffPoint>& points, const std::string& time_header,
                              const std::string& error_header);

// Writes one line per default point to `out`: "default <series> <label> is on the Pareto front", or
// "... is NOT on the Pareto front" followed by the points that dominate it. Returns whether every default
// is on the front (true when there is none). Call after mark_pareto.
// With near_tolerance > 0, a default on the front gets a second line naming the points that are faster
// with an error at most (1 + near_tolerance) times the default's: the default is then on the front only
// by an error difference smaller than that (float rounding, a converged search). The return value stays
// the strict answer.
bool report_defaults_on_front(const std::vector<TradeoffPoint>& points, std::ostream& out,
                              double near_tolerance = 0.0);

} // namespace pelt::bench
