// pelt_write_character OUT.glb|OUT.gltf: writes the test suite's skinned, textured, animated character
// (tests/support/character_model.h: a tube with two joints and the animations Bend, Hop and Sway), so that
// scripts have an animated model of the repository's own (scripts/soak.sh).
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "support/character_model.h"

int main(int argc, char** argv) {
    if (argc != 2 || std::string(argv[1]).starts_with("-")) {
        std::fprintf(stderr, "usage: pelt_write_character OUT.glb|OUT.gltf\n");
        return 2;
    }
    try {
        const std::filesystem::path written = pelt::test::write_character(argv[1]);
        std::printf("%s\n", written.string().c_str());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "pelt_write_character: %s\n", e.what());
        return 1;
    }
}
