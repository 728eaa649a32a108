//! @file load_report.hpp
//! @brief What every scene loader takes and gives back: LoadOptions (grid, heights, up axis,
//! ground detection), LoadReport (what was found, filled in, skipped and doubted) and
//! LoadedScene.
#ifndef WONDER_PHYSICS_IO_LOAD_REPORT_HPP
#define WONDER_PHYSICS_IO_LOAD_REPORT_HPP

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <wonder/physics/scene.hpp>

namespace wonder::physics {

//! Which input axis points up; meshes are rotated so that it becomes +z.
enum class UpAxis { z, y };

//! "z" or "y".
[[nodiscard]] constexpr const char* to_string(UpAxis axis) noexcept {
    return axis == UpAxis::y ? "y" : "z";
}

//! Options shared by the loaders.
struct LoadOptions {
    double grid_size = 700.0;      //!< service-grid edge, metres (`tab:params`)
    double cell = 2.0;             //!< grid cell, metres
    double receiver_height = 1.5;  //!< receiver height above ground, metres
    //! Grid centre; default: the projection origin (GeoJSON) or the centre of the ground plane
    //! (meshes; the mesh's xy box when no ground was found). For meshes it is in the file's
    //! coordinates turned z-up, before recentring (mesh_frame.hpp).
    std::optional<Point2> grid_centre;
    //! The gateway is the boundary service cell nearest to this point (same frame as
    //! grid_centre); default: the grid's south-west corner.
    std::optional<Point2> gateway_hint;
    //! GeoJSON only: keep only polygons tagged `building` or `building:part` (exports often
    //! carry parks or squares too); off by default so untagged hand-made files load.
    bool buildings_only = false;
    //! GeoJSON only: drop self-intersecting footprints with a warning instead of refusing the
    //! file.
    bool skip_invalid_footprints = false;
    double storey_height = 3.0;    //!< metres per `building:levels` level
    double default_height = 10.0;  //!< height of a footprint with no usable height or levels
    //! Meshes only: the file's up axis; empty: z unless the file shows y-up evidence
    //! (mesh_frame.hpp). Sionna/Mitsuba radio scenes are z-up, Blender's OBJ export y-up.
    std::optional<UpAxis> up_axis;
    double ground_tolerance = 0.05;    //!< metres; see the file comment
    double ground_min_fraction = 0.2;  //!< share of the scene's xy box a ground part must cover
};

//! What a loader found, filled in and skipped.
struct LoadReport {
    std::string path;    //!< the file loaded
    std::string format;  //!< "geojson", "mitsuba", "ply" or "obj"
    // GeoJSON
    std::size_t features = 0;               //!< features in the collection
    std::size_t polygon_features = 0;       //!< features with a Polygon geometry
    std::size_t multipolygon_features = 0;  //!< features with a MultiPolygon geometry
    std::size_t skipped_features = 0;       //!< features with another or a null geometry
    std::size_t untagged_polygons = 0;      //!< polygon features without a `building` tag
    std::size_t holes = 0;                  //!< inner rings kept as courtyards
    std::size_t height_from_tag = 0;        //!< buildings whose height came from `height`
    std::size_t height_from_levels = 0;     //!< ... from `building:levels` / `levels`
    std::size_t height_default = 0;         //!< ... from default_height
    std::size_t height_unparsed = 0;        //!< `height` values present but unusable
    std::size_t levels_unparsed = 0;        //!< level counts present but unusable
    std::size_t invalid_footprints = 0;     //!< self-intersecting footprints skipped
    std::size_t material_from_tag = 0;      //!< materials from `building:material`
    std::size_t material_by_height = 0;     //!< materials from the by-height rule
    Point2 origin_lon_lat{0.0, 0.0};        //!< projection origin (lon0, lat0), degrees
    // Meshes
    std::size_t shapes = 0;             //!< Mitsuba shapes / OBJ groups read
    std::size_t skipped_shapes = 0;     //!< Mitsuba shapes of unsupported types
    std::size_t ground_shapes = 0;      //!< parts recognised as the ground
    std::size_t ground_triangles = 0;   //!< triangles dropped as lying in the ground plane
    std::size_t triangles_read = 0;     //!< triangles in the files (after fan splitting)
    std::size_t unknown_materials = 0;  //!< parts whose material name was not recognised
    bool ground_found = false;          //!< a ground part was recognised
    UpAxis up_axis = UpAxis::z;         //!< the file's axis that became +z
    std::string up_axis_source;         //!< "given", "default (...)" or "detected: <why>"
    //! Subtracted from the file's coordinates (turned z-up) in double before the float
    //! conversion: scene = file - offset; zero unless coordinates reach recentre_threshold.
    Vec3 recentre_offset{0.0, 0.0, 0.0};
    // Both
    std::size_t buildings = 0;      //!< entries in Scene::buildings
    std::size_t triangles = 0;      //!< triangles in Scene::mesh
    std::size_t service_cells = 0;  //!< service cells of the grid
    double max_height = 0.0;        //!< tallest roof above ground_z
    double ground_z = 0.0;          //!< height of the ground plane in the scene frame
    double padded_share = 0.0;      //!< share of the window outside the file's data's xy box
    //! What may be wrong with the scene although it loaded, or what a user should know about
    //! how the file was read (an unknown material name and what its faces got instead, ...);
    //! each names the file and the part, feature or value concerned. The loaders never print;
    //! the programs do.
    std::vector<std::string> warnings;
};

//! A loaded scene and its report.
struct LoadedScene {
    Scene scene;        //!< the scene, ready for the physics side
    LoadReport report;  //!< counts of what was found, filled in and skipped
};

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_LOAD_REPORT_HPP
