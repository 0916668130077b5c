// Pareto front, CSV and markdown of pelt-bench's time-against-error sweeps (tradeoff.h).
#include "tradeoff.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>
#include <system_error>

#include "pelt/core/error.h"
#include "pelt/core/files.h"

namespace pelt::bench {

namespace {

namespace fs = std::filesystem;

bool finite(const TradeoffPoint& p) {
    return std::isfinite(p.time_ms) && std::isfinite(p.error);
}

// Whether a dominates b (minimising both): no worse on either axis and better on one.
bool dominates(const TradeoffPoint& a, const TradeoffPoint& b) {
    return finite(a) && finite(b) && a.time_ms <= b.time_ms && a.error <= b.error &&
           (a.time_ms < b.time_ms || a.error < b.error);
}

std::string shortest(double v) {
    char buf[64];
    const auto result = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, result.ptr);
}

std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) {
        return s;
    }
    std::string quoted = "\"";
    for (const char c : s) {
        quoted += c;
        if (c == '"') {
            quoted += '"';
        }
    }
    return quoted + "\"";
}

// A markdown cell must not contain a pipe or a newline.
std::string md_cell(const std::string& s) {
    std::string cell;
    for (const char c : s) {
        if (c == '|') {
            cell += "\\|";
        } else if (c == '\n' || c == '\r') {
            cell += ' ';
        } else {
            cell += c;
        }
    }
    return cell;
}

std::string format_time(double ms) {
    if (!std::isfinite(ms)) {
        return "n/a";
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", std::fabs(ms) >= 100.0 ? 1 : std::fabs(ms) >= 1.0 ? 2 : 3, ms);
    return buf;
}

std::string format_error(double e) {
    if (!std::isfinite(e)) {
        return "n/a";
    }
    if (e == 0.0) {
        return "0";
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2e", e);
    return buf;
}

// The extra columns' names, in the order they are first seen.
std::vector<std::string> extra_names(const std::vector<TradeoffPoint>& points) {
    std::vector<std::string> names;
    for (const TradeoffPoint& p : points) {
        for (const auto& [name, value] : p.extra) {
            bool seen = false;
            for (const std::string& n : names) {
                seen = seen || n == name;
            }
            if (!seen) {
                names.push_back(name);
            }
        }
    }
    return names;
}

std::string extra_value(const TradeoffPoint& p, const std::string& name) {
    for (const auto& [n, value] : p.extra) {
        if (n == name) {
            return value;
        }
    }
    return "";
}

} // namespace

void mark_pareto(std::vector<TradeoffPoint>& points) {
    for (TradeoffPoint& p : points) {
        p.pareto = finite(p);
        for (const TradeoffPoint& q : points) {
            if (p.pareto && &q != &p && dominates(q, p)) {
                p.pareto = false;
            }
        }
    }
}

void write_tradeoff_csv(const fs::path& path, const std::vector<TradeoffPoint>& points,
                        const std::string& time_name, const std::string& error_name) {
    const std::vector<std::string> extras = extra_names(points);
    std::ostringstream csv;
    csv << "series,label," << csv_field(time_name) << "," << csv_field(error_name) << ",default,pareto";
    for (const std::string& name : extras) {
        csv << "," << csv_field(name);
    }
    csv << "\n";
    for (const TradeoffPoint& p : points) {
        csv << csv_field(p.series) << "," << csv_field(p.label) << "," << shortest(p.time_ms) << ","
            << shortest(p.error) << "," << (p.is_default ? 1 : 0) << "," << (p.pareto ? 1 : 0);
        for (const std::string& name : extras) {
            csv << "," << csv_field(extra_value(p, name));
        }
        csv << "\n";
    }
    write_file_text(path, csv.str());
}

std::string tradeoff_markdown(const std::vector<TradeoffPoint>& points, const std::string& time_header,
                              const std::string& error_header) {
    const std::vector<std::string> extras = extra_names(points);
    std::ostringstream md;
    md << "| series | setting | " << md_cell(time_header) << " | " << md_cell(error_header) << " |";
    for (const std::string& name : extras) {
        md << " " << md_cell(name) << " |";
    }
    md << " front |\n|---|---|---:|---:|";
    for (size_t i = 0; i < extras.size(); ++i) {
        md << "---:|";
    }
    md << "---|\n";
    for (const TradeoffPoint& p : points) {
        const std::string bold = p.is_default ? "**" : "";
        md << "| " << md_cell(p.series) << " | " << bold << md_cell(p.label)
           << (p.is_default ? " (default)" : "") << bold << " | " << bold << format_time(p.time_ms) << bold
           << " | " << bold << format_error(p.error) << bold << " |";
        for (const std::string& name : extras) {
            md << " " << md_cell(extra_value(p, name)) << " |";
        }
        md << " " << (p.pareto ? "yes" : "") << " |\n";
    }
    return md.str();
}

bool report_defaults_on_front(const std::vector<TradeoffPoint>& points, std::ostream& out,
                              double near_tolerance) {
    bool all = true;
    for (const TradeoffPoint& p : points) {
        if (!p.is_default) {
            continue;
        }
        out << "default " << p.series << " " << p.label << " (" << format_time(p.time_ms) << " ms, error "
            << format_error(p.error) << ") is " << (p.pareto ? "on" : "NOT on") << " the Pareto front";
        if (!p.pareto) {
            all = false;
            std::string by;
            for (const TradeoffPoint& q : points) {
                if (dominates(q, p)) {
                    by += (by.empty() ? "" : ", ") + q.series + " " + q.label + " (" +
                          format_time(q.time_ms) + " ms, " + format_error(q.error) + ")";
                }
            }
            out << (by.empty() ? " (its time or error is not finite)" : "; dominated by " + by);
        }
        out << "\n";
        if (p.pareto && near_tolerance > 0.0) {
            std::string near;
            for (const TradeoffPoint& q : points) {
                if (finite(q) && q.time_ms < p.time_ms && q.error <= p.error * (1.0 + near_tolerance)) {
                    char excess[32];
                    std::snprintf(excess, sizeof excess, "%+.2g%%", 100.0 * (q.error / p.error - 1.0));
                    near += (near.empty() ? "" : ", ") + q.series + " " + q.label + " (" +
                            format_time(q.time_ms) + " ms, " + excess + ")";
                }
            }
            if (!near.empty()) {
                char tolerance[32];
                std::snprintf(tolerance, sizeof tolerance, "%g%%", 100.0 * near_tolerance);
                out << "  note: faster points with an error within " << tolerance
                    << " of the default's: " << near << "\n";
            }
        }
    }
    return all;
}

} // namespace pelt::bench
