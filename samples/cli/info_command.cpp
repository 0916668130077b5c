// `pelt info`: a bake file's size, bands, config and value ranges; or a glTF model's parts, materials,
// joints and animations.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "pelt/bake/bake_file.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/model.h"

namespace pelt::cli {

namespace {

std::string summarize_model(const std::filesystem::path& path) {
    const engine::Model model = engine::load_model(path);
    const engine::Mesh& mesh = model.mesh;
    std::ostringstream out;
    out << "model " << path.string() << "\n";
    out << "  vertices " << mesh.positions.size() << ", triangles " << mesh.indices.size() / 3 << ", nodes "
        << model.nodes.size() << ", palette joints " << model.joints.size() << "\n";
    for (const engine::Submesh& s : mesh.submeshes) {
        out << "  " << s.name << ": " << s.index_count / 3 << " triangles, "
            << (s.material >= 0 ? "material '" + mesh.materials[size_t(s.material)].name + "'"
                                : "no material")
            << (s.fur ? "" : ", bare skin (no TEXCOORD_0)") << "\n";
    }
    for (const engine::Texture& t : mesh.textures) {
        out << "  texture '" << t.name << "' " << t.width << "x" << t.height << "\n";
    }
    // What `pelt render` bakes for it without --fur (docs/bake.md "Curvature"): one bend's curvature, and
    // the bends it bakes.
    if (!mesh.indices.empty()) {
        const bake::BakeConfig config = engine::default_fur_config(mesh);
        out << "  fur length "
            << engine::default_fur_layout(mesh, config.volume.tile, config.volume.height).fur_length
            << ", mean curvature " << engine::mean_curvature(mesh) << ", default transfer.curvature "
            << config.transfer.curvature << "\n";
        // The bends `pelt render` bakes (docs/rendering.md "Bends").
        out << "  fur bends";
        for (const bake::BakeConfig& bend : engine::default_fur_bends(mesh)) {
            out << " " << bend.transfer.curvature;
        }
        out << "\n";
    }
    out << "  animations " << model.animations.size() << "\n";
    out << std::fixed << std::setprecision(3);
    for (size_t i = 0; i < model.animations.size(); ++i) {
        const engine::Animation& a = model.animations[i];
        out << "    " << i << " '" << a.name << "': " << a.duration() << " s (" << a.start << " .. " << a.end
            << "), " << a.channels.size() << " channels\n";
    }
    for (const std::string& w : model.warnings) {
        out << "  warning: " << w << "\n";
    }
    return out.str();
}

} // namespace

int run_info(const std::vector<std::string>& args) {
    std::vector<std::string> files;
    samples::CommandLine line("info", usage_text);
    line.positionals(files);
    if (!line.parse(args)) {
        return samples::exit_success;
    }
    if (files.size() != 1) {
        throw samples::UsageError("info: expects exactly one FILE.exr|MODEL.gltf|MODEL.glb");
    }
    const std::string extension = std::filesystem::path(files[0]).extension().string();
    const bool model =
        extension == ".gltf" || extension == ".glb" || extension == ".GLTF" || extension == ".GLB";
    std::cout << (model ? summarize_model(files[0]) : bake::summarize_bake_file(files[0]));
    return samples::exit_success;
}

} // namespace pelt::cli
