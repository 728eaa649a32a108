//! @file geojson.hpp
//! @brief GeoJSON building footprints as OpenStreetMap / Overpass exports write them
//! (load_geojson, load_geojson_text).
//!
//! - Coordinates are CRS84 longitude/latitude. They are projected to local metres with a
//!   tangent-plane (local ENU) projection about the centre of the lon/lat bounding box of all
//!   building vertices: x = N cos(phi0) (lon - lon0), y = M (lat - lat0), with N and M the
//!   WGS84 prime-vertical and meridional radii of curvature at phi0. The error grows with the
//!   square of the distance from the origin: about 0.2 m at 1 km north and east of it (at 50
//!   degrees latitude), so it stays below a 2 m grid cell over a city window.
//! - Building height: the `height` property (a number or a string such as "12", "12.5 m",
//!   "40 ft"), else `building:levels` or `levels` times storey_height (3.0 m), else
//!   default_height (10 m). A value that gives no positive finite length (text, "NaN", "inf",
//!   0, negative) falls through to the next rule and is listed in one warning of the report:
//!   OSM tags are hand-typed, and one bad tag should not stop a city. A usable value above
//!   max_building_height (1000 m) is refused: it carries a definite but impossible height,
//!   which means wrong units for the file, and guessing another would hide that. Buildings
//!   left at the default height are listed in a warning too.
//! - Footprints whose edges cross (bow-ties, holes crossing the outer ring) are refused with
//!   the feature and the crossing edges; LoadOptions::skip_invalid_footprints drops them with a
//!   warning instead. There is no repair: splitting a crossed ring guesses which building was
//!   meant. Rings that only touch themselves at a corner are kept.
//! - Material: `building:material` if it names a known material, else the paper's by-height
//!   rule.
//! - A scene with no service cell, or whose gateway would stand in a building, is refused
//!   (require_serviceable); the share of the window outside the footprints' box is reported.
#ifndef WONDER_PHYSICS_IO_GEOJSON_HPP
#define WONDER_PHYSICS_IO_GEOJSON_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <wonder/error.hpp>
#include <wonder/physics/io/load_report.hpp>
#include <wonder/physics/io/scene_checks.hpp>
#include <wonder/physics/io/text.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

namespace detail {

//! A height value as OSM writes it: "12", "12.5 m", "12m", "12,5", "40 ft", "40'"; metres out.
inline std::optional<double> parse_osm_length(std::string text) {
    std::replace(text.begin(), text.end(), ',', '.');
    std::string_view v = text;
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) {
        v.remove_prefix(1);
    }
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) {
        v.remove_suffix(1);
    }
    double scale = 1.0;
    const auto strip = [&v](std::string_view suffix) {
        if (v.size() >= suffix.size() && v.substr(v.size() - suffix.size()) == suffix) {
            v.remove_suffix(suffix.size());
            while (!v.empty() && v.back() == ' ') {
                v.remove_suffix(1);
            }
            return true;
        }
        return false;
    };
    if (strip("ft") || strip("'")) {
        scale = 0.3048;
    } else {
        strip("m");
    }
    const auto value = parse_double(v);
    if (!value) {
        return std::nullopt;
    }
    return *value * scale;
}

//! Longitude/latitude position of GeoJSON, validated.
inline Point2 geojson_position(const nlohmann::json& p, const std::string& where) {
    if (!p.is_array() || p.size() < 2 || !p[0].is_number() || !p[1].is_number()) {
        wonder::detail::fail(ErrorCode::parse_error, where,
                             ": a position must be an array [longitude, latitude]");
    }
    const double lon = p[0].get<double>();
    const double lat = p[1].get<double>();
    if (!std::isfinite(lon) || !std::isfinite(lat) || lon < -180.0 || lon > 180.0 || lat < -90.0 ||
        lat > 90.0) {
        wonder::detail::fail(ErrorCode::parse_error, where, ": position [", lon, ", ", lat,
                             "] is not a CRS84 longitude/latitude");
    }
    return {lon, lat};
}

//! One GeoJSON polygon (array of linear rings) as lon/lat rings, validated.
inline std::vector<Ring> geojson_polygon(const nlohmann::json& rings, const std::string& where) {
    if (!rings.is_array() || rings.empty()) {
        wonder::detail::fail(ErrorCode::parse_error, where,
                             ": polygon coordinates must be a non-empty array of rings");
    }
    std::vector<Ring> out;
    for (std::size_t r = 0; r < rings.size(); ++r) {
        const auto& ring = rings[r];
        const std::string ring_where = where + " ring " + std::to_string(r);
        if (!ring.is_array()) {
            wonder::detail::fail(ErrorCode::parse_error, ring_where, ": a ring must be an array");
        }
        Ring points;
        for (const auto& p : ring) {
            points.push_back(geojson_position(p, ring_where));
        }
        // GeoJSON rings are closed (first == last) and need 4 positions; tolerate an unclosed
        // ring but never fewer than 3 distinct corners.
        if (points.size() >= 2 && points.front() == points.back()) {
            points.pop_back();
        }
        points.erase(std::unique(points.begin(), points.end()), points.end());
        if (points.size() < 3) {
            wonder::detail::fail(ErrorCode::parse_error, ring_where, ": has ", ring.size(),
                                 " positions; a polygon ring needs at least 3 distinct corners");
        }
        out.push_back(std::move(points));
    }
    return out;
}

//! Number from a JSON number or numeric string (OSM tags are often strings).
inline std::optional<double> json_length(const nlohmann::json& v) {
    if (v.is_number()) {
        const double d = v.get<double>();
        return std::isfinite(d) ? std::optional<double>(d) : std::nullopt;
    }
    if (v.is_string()) {
        return parse_osm_length(v.get<std::string>());
    }
    return std::nullopt;
}

//! Where a footprint intersects itself, in words ("edges 2-3 and 5-6 of the outer ring
//! cross"), or nothing: proper crossings of two edges of one ring, of the outer ring and a
//! hole, or of two holes (edges touching at a shared corner do not count, so OSM's
//! self-touching rings pass). Edge k runs from corner k to corner k + 1, counted from 0 as in
//! the file after the closing position. Quadratic per building, with a box test first.
inline std::optional<std::string> footprint_crossing(const Building& b) {
    std::vector<const Ring*> rings{&b.footprint};
    for (const auto& h : b.holes) {
        rings.push_back(&h);
    }
    const auto ring_name = [](std::size_t r) {
        return r == 0 ? std::string("the outer ring") : "hole " + std::to_string(r);
    };
    for (std::size_t ra = 0; ra < rings.size(); ++ra) {
        for (std::size_t rb = ra; rb < rings.size(); ++rb) {
            const Ring& a = *rings[ra];
            const Ring& c = *rings[rb];
            for (std::size_t i = 0; i < a.size(); ++i) {
                const Point2& p = a[i];
                const Point2& q = a[(i + 1) % a.size()];
                for (std::size_t j = ra == rb ? i + 1 : 0; j < c.size(); ++j) {
                    const Point2& u = c[j];
                    const Point2& v = c[(j + 1) % c.size()];
                    if (std::max(p[0], q[0]) < std::min(u[0], v[0]) ||
                        std::max(u[0], v[0]) < std::min(p[0], q[0]) ||
                        std::max(p[1], q[1]) < std::min(u[1], v[1]) ||
                        std::max(u[1], v[1]) < std::min(p[1], q[1])) {
                        continue;
                    }
                    if (segments_cross(p, q, u, v)) {
                        std::ostringstream out;
                        out << "edge " << i << "-" << (i + 1) % a.size() << " of " << ring_name(ra)
                            << " crosses edge " << j << "-" << (j + 1) % c.size() << " of "
                            << (ra == rb ? std::string("the same ring") : ring_name(rb));
                        return out.str();
                    }
                }
            }
        }
    }
    return std::nullopt;
}

}  // namespace detail

//! Loads GeoJSON building footprints from text (see the file comment for projection, height and
//! material rules); `source` names the text in error messages. Polygon and MultiPolygon
//! features become buildings (inner rings become holes; each polygon of a MultiPolygon is its
//! own building); features with other or null geometry are skipped and counted. Throws
//! wonder::Error (parse_error) on text that is not JSON, a document that is not a Feature or
//! FeatureCollection, an unsupported CRS, a ring of fewer than 3 corners, or positions that are
//! not longitude/latitude.
[[nodiscard]] inline LoadedScene load_geojson_text(std::string_view text,
                                                   const std::string& source,
                                                   const LoadOptions& options = {}) {
    LoadedScene out;
    LoadReport& report = out.report;
    report.path = source;
    report.format = "geojson";
    if (!(options.storey_height > 0.0) || !(options.default_height > 0.0) ||
        !(options.storey_height <= max_building_height) ||
        !(options.default_height <= max_building_height)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "storey height ", options.storey_height,
                             " m and default height ", options.default_height,
                             " m must be > 0 and at most 1000 m");
    }
    nlohmann::json doc;
    try {
        doc = nlohmann::json::parse(text.begin(), text.end());
    } catch (const nlohmann::json::exception& e) {
        wonder::detail::fail(ErrorCode::parse_error, source, ": not valid JSON: ", e.what());
    }
    try {
        if (!doc.is_object() || !doc.contains("type") || !doc["type"].is_string()) {
            wonder::detail::fail(ErrorCode::parse_error, source,
                                 ": not GeoJSON (top level is not an object with a \"type\")");
        }
        if (doc.contains("crs") && doc["crs"].is_object()) {
            const auto& crs = doc["crs"];
            std::string crs_name;
            if (crs.contains("properties") && crs["properties"].is_object() &&
                crs["properties"].contains("name") && crs["properties"]["name"].is_string()) {
                crs_name = crs["properties"]["name"].get<std::string>();
            }
            if (crs_name.find("CRS84") == std::string::npos &&
                crs_name.find("4326") == std::string::npos) {
                wonder::detail::fail(ErrorCode::parse_error, source, ": unsupported CRS '",
                                     crs_name, "'; only CRS84 / EPSG:4326 longitude-latitude");
            }
        }
        std::vector<const nlohmann::json*> features;
        const std::string type = doc["type"].get<std::string>();
        if (type == "FeatureCollection") {
            if (!doc.contains("features") || !doc["features"].is_array()) {
                wonder::detail::fail(ErrorCode::parse_error, source,
                                     ": FeatureCollection has no \"features\" array");
            }
            for (const auto& f : doc["features"]) {
                features.push_back(&f);
            }
        } else if (type == "Feature") {
            features.push_back(&doc);
        } else {
            wonder::detail::fail(ErrorCode::parse_error, source, ": GeoJSON type '", type,
                                 "' is neither FeatureCollection nor Feature");
        }
        report.features = features.size();
        // First pass: lon/lat polygons; second: project about their bounding-box centre.
        struct Raw {
            std::vector<Ring> rings;
            const nlohmann::json* properties;
            std::string name;
            std::size_t feature;
        };
        std::vector<Raw> raws;
        for (std::size_t i = 0; i < features.size(); ++i) {
            const auto& f = *features[i];
            const std::string where = source + ": feature " + std::to_string(i);
            if (!f.is_object()) {
                wonder::detail::fail(ErrorCode::parse_error, where,
                                     ": a feature must be an object");
            }
            if (!f.contains("geometry") || f["geometry"].is_null()) {
                ++report.skipped_features;
                continue;
            }
            const auto& g = f["geometry"];
            if (!g.is_object() || !g.contains("type") || !g["type"].is_string()) {
                wonder::detail::fail(ErrorCode::parse_error, where,
                                     ": geometry is not an object with a \"type\"");
            }
            const std::string gtype = g["type"].get<std::string>();
            if (gtype != "Polygon" && gtype != "MultiPolygon") {
                ++report.skipped_features;
                continue;
            }
            if (!g.contains("coordinates")) {
                wonder::detail::fail(ErrorCode::parse_error, where, ": ", gtype,
                                     " has no \"coordinates\"");
            }
            const nlohmann::json* props = f.contains("properties") && f["properties"].is_object()
                                              ? &f["properties"]
                                              : nullptr;
            std::string name = "feature-" + std::to_string(i);
            if (props != nullptr) {
                for (const char* key : {"@id", "id", "name"}) {
                    if (props->contains(key) && (*props)[key].is_string()) {
                        name = (*props)[key].get<std::string>();
                        break;
                    }
                }
            }
            const auto tagged = [props](const char* key) {
                return props != nullptr && props->contains(key) && !(*props)[key].is_null() &&
                       !((*props)[key].is_string() && (*props)[key].get<std::string>() == "no");
            };
            if (!tagged("building") && !tagged("building:part")) {
                ++report.untagged_polygons;
                if (options.buildings_only) {
                    ++report.skipped_features;
                    continue;
                }
            }
            if (gtype == "Polygon") {
                ++report.polygon_features;
                raws.push_back({detail::geojson_polygon(g["coordinates"], where), props, name, i});
            } else {
                ++report.multipolygon_features;
                const auto& polys = g["coordinates"];
                if (!polys.is_array()) {
                    wonder::detail::fail(ErrorCode::parse_error, where,
                                         ": MultiPolygon coordinates must be an array of polygons");
                }
                for (std::size_t k = 0; k < polys.size(); ++k) {
                    raws.push_back(
                        {detail::geojson_polygon(polys[k], where + " polygon " + std::to_string(k)),
                         props, name + "#" + std::to_string(k), i});
                }
            }
        }
        constexpr double inf = std::numeric_limits<double>::infinity();
        double lon_lo = inf;
        double lon_hi = -inf;
        double lat_lo = inf;
        double lat_hi = -inf;
        for (const auto& r : raws) {
            for (const auto& p : r.rings.front()) {
                lon_lo = std::min(lon_lo, p[0]);
                lon_hi = std::max(lon_hi, p[0]);
                lat_lo = std::min(lat_lo, p[1]);
                lat_hi = std::max(lat_hi, p[1]);
            }
        }
        const double lon0 = raws.empty() ? 0.0 : 0.5 * (lon_lo + lon_hi);
        const double lat0 = raws.empty() ? 0.0 : 0.5 * (lat_lo + lat_hi);
        report.origin_lon_lat = {lon0, lat0};
        // WGS84 radii of curvature at lat0.
        constexpr double pi = 3.14159265358979323846;
        constexpr double a = 6378137.0;
        constexpr double e2 = 6.69437999014e-3;
        const double phi = lat0 * pi / 180.0;
        const double w = 1.0 - e2 * std::sin(phi) * std::sin(phi);
        const double prime_vertical = a / std::sqrt(w);
        const double meridional = a * (1.0 - e2) / (w * std::sqrt(w));
        const auto project = [&](const Point2& p) {
            return Point2{prime_vertical * std::cos(phi) * (p[0] - lon0) * pi / 180.0,
                          meridional * (p[1] - lat0) * pi / 180.0};
        };
        std::vector<Building> buildings;
        // Examples for the aggregated warnings: "feature 3 ('way/12'): \"tall\"".
        std::vector<std::string> bad_heights;
        std::vector<std::string> bad_levels;
        std::vector<std::string> defaulted;
        std::vector<std::string> skipped;
        // building:material values that name no known material, and how many buildings had each.
        std::map<std::string, std::size_t> unknown_tags;
        for (const auto& r : raws) {
            const std::string label =
                "feature " + std::to_string(r.feature) + " ('" + r.name + "')";
            Building b;
            b.name = r.name;
            for (const auto& p : r.rings.front()) {
                b.footprint.push_back(project(p));
            }
            std::size_t holes = 0;
            for (std::size_t h = 1; h < r.rings.size(); ++h) {
                Ring hole;
                for (const auto& p : r.rings[h]) {
                    hole.push_back(project(p));
                }
                if (std::abs(signed_area(hole)) > 0.0) {
                    b.holes.push_back(std::move(hole));
                    ++holes;
                }
            }
            // Before the area test: a bow-tie has zero signed area but is a crossing.
            if (const auto crossing = detail::footprint_crossing(b)) {
                if (!options.skip_invalid_footprints) {
                    wonder::detail::fail(ErrorCode::invalid_input, source, ": ", label,
                                         " has a self-intersecting footprint: ", *crossing,
                                         "; fix the polygon, or skip such footprints "
                                         "(skip_invalid_footprints)");
                }
                ++report.invalid_footprints;
                skipped.push_back(label);
                continue;
            }
            if (!(std::abs(signed_area(b.footprint)) > 1e-6)) {
                wonder::detail::fail(ErrorCode::parse_error, source, ": building ", r.name,
                                     " has a footprint of zero area");
            }
            report.holes += holes;
            const auto tag = [&](const char* key) -> const nlohmann::json* {
                if (r.properties == nullptr || !r.properties->contains(key)) {
                    return nullptr;
                }
                const auto& v = (*r.properties)[key];
                return v.is_null() ? nullptr : &v;
            };
            // 0 means "not known yet"; every rule below only accepts positive heights. Unusable
            // values (text, NaN, inf, <= 0) fall through to the next rule with a warning; a
            // usable value above max_building_height is refused (see the file comment).
            double height = 0.0;
            if (const auto* h = tag("height")) {
                const auto value = detail::json_length(*h);
                if (value && *value > max_building_height) {
                    wonder::detail::fail(ErrorCode::invalid_input, source, ": ", label,
                                         " has height ", h->dump(),
                                         ", above the 1000 m limit (wrong units?)");
                }
                if (value && *value > 0.0) {
                    height = *value;
                    ++report.height_from_tag;
                } else {
                    ++report.height_unparsed;
                    bad_heights.push_back(label + ": " + h->dump());
                }
            }
            if (height == 0.0) {
                for (const char* key : {"building:levels", "levels"}) {
                    if (const auto* l = tag(key)) {
                        const auto levels = detail::json_length(*l);
                        if (levels && *levels * options.storey_height > max_building_height) {
                            wonder::detail::fail(ErrorCode::invalid_input, source, ": ", label,
                                                 " has ", key, " = ", l->dump(), ", which at ",
                                                 options.storey_height,
                                                 " m a storey is above the 1000 m limit");
                        }
                        if (levels && *levels > 0.0) {
                            height = *levels * options.storey_height;
                            ++report.height_from_levels;
                            break;
                        }
                        ++report.levels_unparsed;
                        bad_levels.push_back(label + ": " + key + " " + l->dump());
                    }
                }
            }
            if (height == 0.0) {
                height = options.default_height;
                ++report.height_default;
                defaulted.push_back(label);
            }
            b.height = height;
            b.material = Material::unknown;
            if (const auto* m = tag("building:material"); m != nullptr && m->is_string()) {
                b.material = material_from_name(m->get<std::string>());
                if (b.material == Material::unknown) {
                    ++unknown_tags[m->get<std::string>()];
                }
            }
            if (b.material == Material::unknown) {
                b.material = material_for_height(b.height);
                ++report.material_by_height;
            } else {
                ++report.material_from_tag;
            }
            buildings.push_back(std::move(b));
        }
        if (!bad_heights.empty()) {
            report.warnings.push_back(source + ": " + std::to_string(bad_heights.size()) +
                                      " unusable `height` values (not a positive length) fell "
                                      "through to the levels or the default: " +
                                      detail::examples(bad_heights));
        }
        if (!bad_levels.empty()) {
            report.warnings.push_back(source + ": " + std::to_string(bad_levels.size()) +
                                      " unusable level counts (not a positive number) were "
                                      "ignored: " +
                                      detail::examples(bad_levels));
        }
        if (!defaulted.empty()) {
            std::ostringstream message;
            message << source << ": " << defaulted.size() << " of " << buildings.size()
                    << " buildings have no usable height or levels and stand "
                    << options.default_height
                    << " m tall (the default height): " << detail::examples(defaulted);
            report.warnings.push_back(message.str());
        }
        if (!skipped.empty()) {
            report.warnings.push_back(
                source + ": " + std::to_string(skipped.size()) +
                " self-intersecting footprints were skipped: " + detail::examples(skipped));
        }
        for (const auto& [value, count] : unknown_tags) {
            report.warnings.push_back(
                std::string(source) + ": building:material '" + value +
                "' is not an ITU-R P.2040 name (" + std::to_string(count) + " building" +
                (count == 1 ? "" : "s") +
                "); they take the height rule (concrete <= 15 m, glass <= 40 m, metal above)");
        }
        const Point2 centre = options.grid_centre.value_or(Point2{0.0, 0.0});
        ServiceGrid grid = make_grid(centre[0], centre[1], options.grid_size, options.cell,
                                     options.receiver_height);
        const Point2 hint = options.gateway_hint.value_or(Point2{grid.origin_x, grid.origin_y});
        std::string scene_name = std::filesystem::path(source).stem().string();
        out.scene = scene_from_buildings(std::move(scene_name), std::move(buildings),
                                         std::move(grid), hint);
        out.scene.gateway = boundary_gateway(out.scene.grid, hint);
    } catch (const nlohmann::json::exception& e) {
        wonder::detail::fail(ErrorCode::parse_error, source,
                             ": unexpected GeoJSON structure: ", e.what());
    }
    report.buildings = out.scene.buildings.size();
    report.triangles = out.scene.mesh.size();
    report.service_cells = out.scene.grid.service_count();
    report.max_height = out.scene.max_height();
    Bounds3 data;
    for (const auto& b : out.scene.buildings) {
        for (const auto& p : b.footprint) {
            data.add(Vec3{p[0], p[1], 0.0});
        }
    }
    require_serviceable(out.scene, source);
    detail::note_padding(report, out.scene.grid, data);
    detail::note_gateway(report, out.scene);
    return out;
}

//! Loads a GeoJSON file of building footprints (see load_geojson_text).
[[nodiscard]] inline LoadedScene load_geojson(const std::filesystem::path& path,
                                              const LoadOptions& options = {}) {
    const std::string text = detail::read_file(path);
    return load_geojson_text(text, path.string(), options);
}

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_GEOJSON_HPP
