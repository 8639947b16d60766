// meshres export and the glTF / GLB / Draco readers and writers: counts
// against the stream's own block headers, round trips within the
// quantization step (Hausdorff), the Khronos glTF-Validator, Draco's own
// decoder, three.js as a real client, determinism, and adversarial input.

#include "core/error.h"
#include "core/export/lod_export.h"
#include "core/geometry/vertex_normals.h"
#include "core/io/draco_io.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "stream/stream.h"
#include "tests/cli_run.h"
#include "tests/test_data.h"

#include <Eigen/Geometry>
#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace fs = std::filesystem;
using namespace meshres;

namespace {

using Run = test::CliRun;
using test::cli;
using test::shell;
using test::slurp;
using test::spit;

bool have_command(const std::string& name)
{
    return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

fs::path js_dir() { return fs::path(MESHRES_SOURCE_DIR) / "tools" / "js"; }

/// Node and the npm packages of tools/js (installed by tools/install_deps.sh).
bool have_js_tools()
{
    return have_command("node") && fs::exists(js_dir() / "node_modules" / "gltf-validator") &&
           fs::exists(js_dir() / "node_modules" / "three") && fs::exists(js_dir() / "node_modules" / "draco3d");
}

std::vector<nlohmann::json> json_lines(const std::string& text)
{
    std::vector<nlohmann::json> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (!line.empty() && line.front() == '{')
            out.push_back(nlohmann::json::parse(line));
    return out;
}

/// Level -> (vertices, faces) from the stream's block headers.
struct LevelCounts
{
    std::uint32_t vertices = 0, faces = 0;
};

std::map<unsigned, LevelCounts> stream_levels(const fs::path& mrs)
{
    std::map<unsigned, LevelCounts> out;
    const stream::Decoder d = stream::read_file(mrs);
    for (const auto& b : d.blocks())
        if (b.ends_level && b.level != 0xffff)
            out[b.level] = {b.vertices, b.faces};
    return out;
}

/// A stream of fandisk with 3 levels, built once per test run.
fs::path fandisk_stream()
{
    static const fs::path path = [] {
        const fs::path d = test::scratch_dir("export_stream");
        const fs::path mrs = d / "fandisk.mrs";
        const Run r = cli("build " + (test::samples_dir() / "fandisk.off").string() + " -o " + mrs.string() +
                              " --levels 3 -q",
                          d);
        REQUIRE(r.code == 0);
        return mrs;
    }();
    return path;
}

/// Exports the stream into a fresh directory with the given flags.
fs::path export_to(const std::string& tag, const std::string& flags)
{
    const fs::path d = test::scratch_dir("export_" + tag);
    const Run r = cli("export " + fandisk_stream().string() + " --out-dir " + d.string() + " -q " + flags, d);
    INFO(r.err);
    REQUIRE(r.code == 0);
    return d;
}

IndexedMesh level_mesh(unsigned level)
{
    const stream::Decoder d = stream::read_file(fandisk_stream(), static_cast<std::uint16_t>(level));
    return d.mesh().to_indexed();
}

std::string u32le(std::uint32_t v)
{
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i)
        s[std::size_t(i)] = char((v >> (8 * i)) & 0xff);
    return s;
}

/// A GLB container around `json` and `bin` (both padded to 4 bytes).
std::string make_glb(std::string json, std::string bin)
{
    json.resize((json.size() + 3) / 4 * 4, ' ');
    bin.resize((bin.size() + 3) / 4 * 4, '\0');
    const std::size_t total = 12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size());
    std::string out = "glTF" + u32le(2) + u32le(std::uint32_t(total)) + u32le(std::uint32_t(json.size())) + "JSON";
    out += json;
    if (!bin.empty())
        out += u32le(std::uint32_t(bin.size())) + std::string("BIN\0", 4) + bin;
    return out;
}

template <class T>
void put(std::string& s, T v)
{
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    s.append(b, sizeof(T));
}

/// One triangle: 3 float positions then 3 uint16 indices.
std::string triangle_bin(std::uint16_t i0 = 0, std::uint16_t i1 = 1, std::uint16_t i2 = 2)
{
    std::string b;
    for (const float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f})
        put(b, f);
    for (const std::uint16_t i : {i0, i1, i2})
        put(b, i);
    put(b, std::uint16_t{0});
    return b;
}

const std::string kTriangleJson =
    R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
    R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":4}]}],)"
    R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},)"
    R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],)"
    R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
    R"("buffers":[{"byteLength":44}]})";

std::string replaced(std::string s, const std::string& from, const std::string& to)
{
    const auto at = s.find(from);
    REQUIRE_MESSAGE(at != std::string::npos, from);
    s.replace(at, from.size(), to);
    return s;
}

std::uint32_t u32_at(const std::string& s, std::size_t at)
{
    std::uint32_t v = 0;
    std::memcpy(&v, s.data() + at, 4);
    return v;
}

/// The JSON chunk of a GLB file.
nlohmann::json glb_json(const std::string& glb) { return nlohmann::json::parse(glb.substr(20, u32_at(glb, 12))); }

/// The NORMAL attribute of the first primitive of mesh `mesh` of a GLB
/// file, read here from the accessor (float, or normalized int16 as
/// KHR_mesh_quantization stores it), independently of core/io.
std::vector<Eigen::Vector3f> glb_normals(const std::string& glb, std::size_t mesh = 0)
{
    const nlohmann::json j = glb_json(glb);
    const std::size_t bin = 20 + u32_at(glb, 12) + 8;
    REQUIRE(glb.size() >= bin);
    const auto& prim = j["meshes"][mesh]["primitives"][0];
    REQUIRE(prim["attributes"].contains("NORMAL"));
    const auto& acc = j["accessors"][prim["attributes"]["NORMAL"].get<std::size_t>()];
    const auto& view = j["bufferViews"][acc["bufferView"].get<std::size_t>()];
    const int type = acc["componentType"];
    REQUIRE((type == 5126 || (type == 5122 && acc.value("normalized", false))));
    const std::size_t element = type == 5126 ? 12 : 6, stride = view.value("byteStride", element);
    const std::size_t start = bin + view.value("byteOffset", std::size_t(0)) + acc.value("byteOffset", std::size_t(0));
    const std::size_t count = acc["count"];
    REQUIRE(start + (count ? (count - 1) * stride + element : 0) <= glb.size());
    std::vector<Eigen::Vector3f> out(count);
    for (std::size_t i = 0; i < count; ++i)
        for (int k = 0; k < 3; ++k)
        {
            const char* at = glb.data() + start + i * stride;
            if (type == 5126)
                std::memcpy(&out[i][k], at + 4 * k, 4);
            else
            {
                std::int16_t q;
                std::memcpy(&q, at + 2 * k, 2);
                out[i][k] = std::max(float(q) / 32767.0f, -1.0f);
            }
        }
    return out;
}

IndexedMesh read_glb_bytes(const std::string& bytes)
{
    return read_mesh_from_memory(bytes, MeshFormat::glb, "test.glb");
}

} // namespace

TEST_SUITE("export")
{
    TEST_CASE("export writes every level file and the bundle, with the stream's counts")
    {
        const auto levels = stream_levels(fandisk_stream());
        REQUIRE(levels.size() == 3);
        const fs::path d = export_to("all", "--format glb,gltf,drc");
        for (const auto& [k, c] : levels) {
            for (const char* ext : {".glb", ".gltf", ".drc"}) {
                const fs::path p = d / ("level_" + std::to_string(k) + ext);
                CAPTURE(p);
                REQUIRE(fs::exists(p));
                const IndexedMesh m = read_mesh(p);
                CHECK(m.n_vertices() == c.vertices);
                CHECK(m.n_faces() == c.faces);
            }
            CHECK(fs::exists(d / ("level_" + std::to_string(k) + ".bin")));
        }
        // The bundle: the default scene shows the finest level...
        const IndexedMesh bundle = read_mesh(d / "lods.glb");
        CHECK(bundle.n_faces() == levels.at(0).faces);
        // ...and every level is in it, finest first, described in extras.
        const std::string glb = slurp(d / "lods.glb");
        const auto j = glb_json(glb);
        REQUIRE(j["meshes"].size() == 3);
        CHECK(j["asset"]["generator"] == "meshres 0.1");
        CHECK(j["nodes"][0]["extensions"]["MSFT_lod"]["ids"] == nlohmann::json::array({1, 2}));
        const auto& cov = j["nodes"][0]["extras"]["MSFT_screencoverage"];
        REQUIRE(cov.size() == 3);
        for (std::size_t k = 0; k < 3; ++k) {
            const auto& e = j["meshes"][k]["extras"];
            CHECK(e["level"] == k);
            CHECK(e["vertices"] == levels.at(unsigned(k)).vertices);
            CHECK(e["faces"] == levels.at(unsigned(k)).faces);
            CHECK(e["resolution"].get<double>() > 0);
            CHECK(e["spread"].get<double>() > 0);
            CHECK(e.contains("error"));
            CHECK(cov[k].get<double>() > 0);
            CHECK(cov[k].get<double>() <= 1);
            if (k > 0)
                CHECK(cov[k].get<double>() <= cov[k - 1].get<double>());
        }
        CHECK(j["scenes"][0]["nodes"] == nlohmann::json::array({0}));
        // MSFT_screencoverage (lod_export.h): below value k, level k+1's
        // median edge spans at most 4 pixels of a 1080-pixel viewport, the
        // object's diagonal spanning that fraction of it; the last value is
        // the coarsest diagonal at one pixel.
        const IndexedMesh finest = level_mesh(0);
        const auto [lo, hi] = position_bounds(finest.positions);
        const double diagonal = (hi - lo).cast<double>().norm();
        for (std::size_t k = 0; k + 1 < 3; ++k) {
            CAPTURE(k);
            const double next = j["meshes"][k + 1]["extras"]["resolution"];
            const double pixels = next / diagonal * cov[k].get<double>() * 1080;
            if (cov[k].get<double>() < 1 && (k == 0 || cov[k] < cov[k - 1]))
                CHECK(pixels == doctest::Approx(4).epsilon(1e-6));
            else
                CHECK(pixels <= 4 * (1 + 1e-6));
        }
        CHECK(cov[2].get<double>() == doctest::Approx(std::min(1.0 / 1080, cov[1].get<double>())).epsilon(1e-12));
    }

    TEST_CASE("exported normals are the level's area-weighted normals, unit and agreeing with the winding")
    {
        const fs::path plain = export_to("normals", "--format glb");
        const fs::path quant = export_to("normals_q", "--quantize --format glb");
        for (unsigned k = 0; k < 3; ++k) {
            CAPTURE(k);
            const IndexedMesh level = level_mesh(k);
            const std::string name = "level_" + std::to_string(k) + ".glb";
            const std::vector<Eigen::Vector3f> got = glb_normals(slurp(plain / name)), expect = area_weighted_normals(level);
            REQUIRE(got.size() == level.n_vertices());
            CHECK(got == expect); // float32, stored exactly
            // independently of vertex_normals: each normal points along the
            // sum of its faces' cross products (the outward side of a
            // counter-clockwise winding) and is unit
            std::vector<Eigen::Vector3d> sum(level.n_vertices(), Eigen::Vector3d::Zero());
            for (const auto& t : level.triangles) {
                const Eigen::Vector3d a = level.positions[t[0]].cast<double>(), b = level.positions[t[1]].cast<double>(),
                                      c = level.positions[t[2]].cast<double>();
                for (const auto v : t)
                    sum[v] += (b - a).cross(c - a);
            }
            double worst_angle = 0, worst_length = 0;
            for (std::size_t v = 0; v < got.size(); ++v) {
                worst_length = std::max(worst_length, std::abs(double(got[v].norm()) - 1));
                const Eigen::Vector3d n = got[v].cast<double>(); // atan2: acos is ill-conditioned near 0
                worst_angle = std::max(worst_angle, std::atan2(n.cross(sum[v]).norm(), n.dot(sum[v])) * 180 / M_PI);
            }
            CHECK(worst_length < 1e-6);
            CHECK(worst_angle < 1e-3); // degrees
            // KHR_mesh_quantization: normalized int16, within 1/32767 per component
            const std::vector<Eigen::Vector3f> q = glb_normals(slurp(quant / name));
            REQUIRE(q.size() == expect.size());
            double worst_q = 0;
            for (std::size_t v = 0; v < q.size(); ++v)
                worst_q = std::max(worst_q, double((q[v] - expect[v]).cwiseAbs().maxCoeff()));
            CHECK(worst_q <= 0.5 / 32767 + 1e-7);
        }
    }

    TEST_CASE("--levels picks levels; bad options fail before writing anything")
    {
        const fs::path d = export_to("some", "--levels 2,0 --format drc --no-bundle");
        CHECK(fs::exists(d / "level_0.drc"));
        CHECK(fs::exists(d / "level_2.drc"));
        CHECK_FALSE(fs::exists(d / "level_1.drc"));
        CHECK_FALSE(fs::exists(d / "lods.glb"));
        const fs::path e = test::scratch_dir("export_bad");
        const std::string in = fandisk_stream().string() + " --out-dir " + e.string();
        CHECK(cli("export " + in + " --levels 7", e).code != 0);
        CHECK(cli("export " + in + " --levels 1,x", e).code != 0);
        CHECK(cli("export " + in + " --format fbx", e).code != 0);
        CHECK(cli("export " + in + " --draco-position-bits 0", e).code != 0);
        const fs::path bad = e / "bad.mrs";
        spit(bad, "MRES garbage");
        const Run r = cli("export " + bad.string() + " --out-dir " + (e / "new").string(), e);
        CHECK(r.code != 0);
        CHECK(r.err.find("bad.mrs") != std::string::npos);
        for (const auto& entry : fs::directory_iterator(e)) {
            const std::string f = entry.path().filename().string();
            CHECK_MESSAGE((f == "stdout.txt" || f == "stderr.txt" || f == "bad.mrs"), f);
        }
    }

    TEST_CASE("a file that cannot be written leaves every file of the export as it was")
    {
        const fs::path d = test::scratch_dir("export_together");
        spit(d / "level_0.glb", "old level 0");
        fs::create_directory(d / "lods.glb"); // the bundle, written last, cannot replace a directory
        const Run r = cli("export " + fandisk_stream().string() + " --out-dir " + d.string() + " -q --format glb,drc", d);
        CHECK(r.code != 0);
        CHECK(r.err.find("lods.glb") != std::string::npos);
        CHECK(slurp(d / "level_0.glb") == "old level 0");
        for (const auto& entry : fs::directory_iterator(d)) {
            const std::string f = entry.path().filename().string();
            CHECK_MESSAGE((f == "stdout.txt" || f == "stderr.txt" || f == "level_0.glb" || f == "lods.glb"), f);
        }
    }

    TEST_CASE("--out-dir is created when missing, after the stream was read")
    {
        const fs::path e = test::scratch_dir("export_mkdir");
        const fs::path d = e / "a" / "b";
        const Run r = cli("export " + fandisk_stream().string() + " --out-dir " + d.string() + " -q --levels 1", e);
        CHECK(r.code == 0);
        CHECK(fs::exists(d / "level_1.glb"));
        CHECK(fs::exists(d / "lods.glb"));
    }

    TEST_CASE("exports are byte-identical run to run")
    {
        const std::string flags = "--format glb,gltf,drc";
        const fs::path a = export_to("det_a", flags), b = export_to("det_b", flags);
        for (const char* f : {"level_0.glb", "level_1.gltf", "level_1.bin", "level_2.drc", "lods.glb"})
            CHECK_MESSAGE(slurp(a / f) == slurp(b / f), f);
        const fs::path c = export_to("det_c", "--draco"), e = export_to("det_e", "--draco");
        CHECK(slurp(c / "lods.glb") == slurp(e / "lods.glb"));
    }

    TEST_CASE("round trip: export then read back within one quantization step (Hausdorff)")
    {
        const fs::path plain = export_to("rt_plain", "--format glb,gltf,drc");
        const fs::path draco = export_to("rt_draco", "--draco --draco-position-bits 12");
        const fs::path quant = export_to("rt_quant", "--quantize --format glb,gltf");
        const fs::path dquant = export_to("rt_dquant", "--quantize --draco");
        for (unsigned k = 0; k < 3; ++k) {
            CAPTURE(k);
            const IndexedMesh level = level_mesh(k);
            const std::string name = "level_" + std::to_string(k);
            struct Case
            {
                fs::path file;
                double step;
            };
            const Case cases[] = {
                {plain / (name + ".glb"), 0.0},
                {plain / (name + ".gltf"), 0.0},
                {plain / (name + ".drc"), draco_quantization_step(level, 14)},
                {draco / (name + ".glb"), draco_quantization_step(level, 12)},
                {quant / (name + ".glb"), gltf_quantization_step(level)},
                {quant / (name + ".gltf"), gltf_quantization_step(level)},
                {dquant / (name + ".glb"), gltf_quantization_step(level)},
            };
            for (const Case& c : cases) {
                CAPTURE(c.file);
                const IndexedMesh back = read_mesh(c.file);
                CHECK(back.n_faces() == level.n_faces());
                const HausdorffResult h = hausdorff(level, back);
                MESSAGE(c.file.filename().string() << " " << c.file.parent_path().filename().string()
                                                   << ": Hausdorff " << h.distance << " vs step " << c.step);
                if (c.step == 0.0) {
                    // float32 positions and the faces are stored exactly.
                    CHECK(back.positions == level.positions);
                    CHECK(back.triangles == level.triangles);
                    CHECK(h.distance <= 1e-12 * bbox_diagonal(level));
                } else
                    CHECK(h.distance <= c.step);
            }
        }
    }

    TEST_CASE("draco_decoder decodes each .drc to the level's vertex and face counts")
    {
        if (!have_command("draco_decoder")) {
            MESSAGE("skipped: draco_decoder (Debian package draco) is not installed");
            return;
        }
        const fs::path d = export_to("drc", "--format drc --no-bundle");
        for (const auto& level : stream_levels(fandisk_stream())) {
            const auto& [k, c] = level;
            const fs::path drc = d / ("level_" + std::to_string(k) + ".drc");
            const fs::path ply = d / ("decoded_" + std::to_string(k) + ".ply");
            REQUIRE(shell("draco_decoder -i " + drc.string() + " -o " + ply.string(), d).code == 0);
            const IndexedMesh m = read_mesh(ply);
            CAPTURE(level.first); // CAPTURE is a lambda: clang 14 cannot capture a binding
            CHECK(m.n_vertices() == c.vertices);
            CHECK(m.n_faces() == c.faces);
            // and to the level's surface, within one 14-bit step (Draco's decoder, not ours)
            const IndexedMesh built = level_mesh(k);
            const double step = draco_quantization_step(built, 14);
            const HausdorffResult h = hausdorff(built, m);
            CHECK(h.distance <= step);
            CHECK(h.distance > 0); // quantized: not the float positions
        }
    }

    TEST_CASE("glTF-Validator: no errors and no warnings in any exported .glb or .gltf")
    {
        if (!have_js_tools()) {
            MESSAGE("skipped: node or tools/js/node_modules missing (run tools/install_deps.sh)");
            return;
        }
        struct Variant
        {
            const char* tag;
            const char* flags;
        };
        const Variant variants[] = {{"v_plain", "--format glb,gltf"},
                                    {"v_draco", "--format glb,gltf --draco"},
                                    {"v_quant", "--format glb,gltf --quantize"},
                                    {"v_draco_quant", "--format glb,gltf --draco --quantize"},
                                    {"v_nonormals", "--format glb --no-normals"}};
        for (const Variant& v : variants) {
            CAPTURE(v.tag);
            const fs::path d = export_to(v.tag, v.flags);
            std::string files;
            int expected = 0;
            for (const auto& e : fs::directory_iterator(d))
                if (e.path().extension() == ".glb" || e.path().extension() == ".gltf") {
                    files += " " + e.path().string();
                    ++expected;
                }
            const Run r = shell("node " + (js_dir() / "validate.mjs").string() + files, d);
            INFO(r.err);
            REQUIRE(r.code == 0);
            const auto reports = json_lines(r.out);
            REQUIRE(int(reports.size()) == expected);
            for (const auto& rep : reports) {
                CAPTURE(rep.dump());
                CHECK(rep["numErrors"] == 0);
                CHECK(rep["numWarnings"] == 0);
                CHECK(rep["numHints"] == 0);
                // The only infos: the validator does not know KHR_draco_mesh_compression
                // and MSFT_lod, so it cannot see that the objects they use are used.
                for (const auto& issue : rep["issues"]) {
                    const std::string code = issue[1];
                    const std::string msg = issue[3];
                    const bool unknown_ext = code == "UNSUPPORTED_EXTENSION" &&
                                             (msg.find("KHR_draco_mesh_compression") != std::string::npos ||
                                              msg.find("MSFT_lod") != std::string::npos);
                    const bool lod_node = code == "UNUSED_OBJECT" &&
                                          rep["file"].get<std::string>().find("lods.glb") != std::string::npos &&
                                          issue[2].get<std::string>().rfind("/nodes/", 0) == 0;
                    const bool draco_view = code == "UNUSED_OBJECT" && std::string(v.tag).rfind("v_draco", 0) == 0 &&
                                            issue[2].get<std::string>().rfind("/bufferViews/", 0) == 0;
                    CHECK_MESSAGE((unknown_ext || lod_node || draco_view), code << " " << msg);
                }
                if (std::string(v.tag).rfind("v_draco", 0) != 0 &&
                    rep["file"].get<std::string>().find("lods.glb") == std::string::npos)
                    CHECK(rep["numInfos"] == 0);
            }
        }
    }

    TEST_CASE("three.js GLTFLoader (with DRACOLoader) loads lods.glb and a Draco level with the right triangles")
    {
        if (!have_js_tools()) {
            MESSAGE("skipped: node or tools/js/node_modules missing (run tools/install_deps.sh)");
            return;
        }
        const auto levels = stream_levels(fandisk_stream());
        const fs::path plain = export_to("three_plain", "");
        const fs::path draco = export_to("three_draco", "--draco");
        const fs::path quant = export_to("three_quant", "--quantize");
        const fs::path dquant = export_to("three_dquant", "--quantize --draco");
        const Run r = shell("node " + (js_dir() / "check_three.mjs").string() + " " + (plain / "lods.glb").string() +
                                " " + (draco / "lods.glb").string() + " " + (quant / "lods.glb").string() + " " +
                                (dquant / "lods.glb").string() + " " + (draco / "level_1.glb").string(),
                            plain);
        INFO(r.out);
        INFO(r.err);
        REQUIRE(r.code == 0);
        const auto reports = json_lines(r.out);
        REQUIRE(reports.size() == 5);
        for (std::size_t i = 0; i < 4; ++i) {
            const auto& rep = reports[i];
            CAPTURE(rep.dump());
            CHECK(rep["sceneTriangles"] == levels.at(0).faces);
            REQUIRE(rep["meshes"].size() == levels.size());
            for (const auto& m : rep["meshes"]) {
                const unsigned k = m["index"];
                CHECK(m["triangles"] == levels.at(k).faces);
                CHECK(m["vertices"] == levels.at(k).vertices);
                CHECK(m["hasNormals"] == true);
            }
            REQUIRE(rep["lod"].size() == levels.size());
            for (std::size_t k = 0; k < levels.size(); ++k) {
                CHECK(rep["lod"][k]["triangles"] == levels.at(unsigned(k)).faces);
                if (k > 0)
                    CHECK(rep["lod"][k]["distance"].get<double>() > rep["lod"][k - 1]["distance"].get<double>());
            }
        }
        CHECK(reports[4]["sceneTriangles"] == levels.at(1).faces);
        MESSAGE("three.js r" << reports[0]["three"].get<std::string>() << ": lods.glb triangles per level "
                             << reports[1]["meshes"].dump());
    }

    TEST_CASE("extract, normalize and stats read and write .glb, .gltf and .drc by extension")
    {
        const fs::path d = test::scratch_dir("export_extract");
        const std::string mrs = fandisk_stream().string();
        const auto levels = stream_levels(fandisk_stream());
        for (const char* ext : {".glb", ".gltf", ".drc"}) {
            CAPTURE(ext);
            const fs::path out = d / (std::string("l1") + ext);
            REQUIRE(cli("extract " + mrs + " -o " + out.string() + " --level 1 -q", d).code == 0);
            const IndexedMesh m = read_mesh(out);
            CHECK(m.n_faces() == levels.at(1).faces);
            const Run s = cli("stats " + out.string() + " --json", d);
            REQUIRE(s.code == 0);
            CHECK(nlohmann::json::parse(s.out)["faces"] == levels.at(1).faces);
            const fs::path norm = d / (std::string("n1") + ext);
            REQUIRE(cli("normalize " + out.string() + " -o " + norm.string() + " -q", d).code == 0);
            CHECK(read_mesh(norm).n_faces() > 0);
        }
        CHECK(cli("extract " + mrs + " -o " + (d / "x.stl").string(), d).code != 0);
        CHECK(cli("build " + (d / "l1.glb").string() + " -o " + (d / "from_glb.mrs").string() + " --levels 2 -q", d)
                  .code == 0);
    }

    TEST_CASE("glTF reader: node transforms compose, negative determinants flip, strips and fans, quantized POSITION")
    {
        const std::string bin = triangle_bin();
        // Parent translates by (10,0,0) and rotates 90 degrees about z; the child scales by 2.
        const std::string tree = replaced(
            kTriangleJson, R"("nodes":[{"mesh":0}])",
            R"("nodes":[{"translation":[10,0,0],"rotation":[0,0,0.70710678118654752,0.70710678118654752],"children":[1]},)"
            R"({"scale":[2,2,2],"mesh":0}])");
        const IndexedMesh m = read_glb_bytes(make_glb(tree, bin));
        REQUIRE(m.n_vertices() == 3);
        CHECK(m.positions[1].isApprox(Eigen::Vector3f(10, 2, 0), 1e-6f)); // (1,0,0) -> scale 2 -> rot -> translate
        CHECK(m.positions[2].isApprox(Eigen::Vector3f(8, 0, 0), 1e-6f));
        // A matrix with a mirror: the face is flipped to stay outward.
        const std::string mirror = replaced(kTriangleJson, R"("nodes":[{"mesh":0}])",
                                            R"("nodes":[{"matrix":[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],"mesh":0}])");
        const IndexedMesh f = read_glb_bytes(make_glb(mirror, bin));
        CHECK(f.triangles[0] == Triangle{0, 2, 1});
        CHECK(f.positions[1].x() == -1.0f);
        // Two instances of one mesh are merged.
        const std::string two = replaced(kTriangleJson, R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}])",
                                         R"("scenes":[{"nodes":[0,1]}],"nodes":[{"mesh":0},{"mesh":0,"translation":[0,0,1]}])");
        const IndexedMesh t = read_glb_bytes(make_glb(two, bin));
        CHECK(t.n_faces() == 2);
        CHECK(t.triangles[1] == Triangle{3, 4, 5});
        // A strip of 4 indices is 2 triangles; a fan too.
        std::string sbin;
        for (const float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 1.f, 1.f, 0.f})
            put(sbin, v);
        std::string strip = replaced(
            replaced(replaced(kTriangleJson, R"("indices":1,"mode":4)", R"("mode":5)"), R"("count":3,"type":"VEC3")",
                     R"("count":4,"type":"VEC3")"),
            R"("byteLength":36})", R"("byteLength":48})");
        strip = replaced(strip, R"("buffers":[{"byteLength":44}])", R"("buffers":[{"byteLength":48}])");
        const IndexedMesh s = read_glb_bytes(make_glb(strip, sbin));
        REQUIRE(s.n_faces() == 2);
        CHECK(s.triangles[0] == Triangle{0, 1, 2});
        CHECK(s.triangles[1] == Triangle{2, 1, 3});
        const IndexedMesh fan = read_glb_bytes(make_glb(replaced(strip, R"("mode":5)", R"("mode":6)"), sbin));
        REQUIRE(fan.n_faces() == 2);
        CHECK(fan.triangles[1] == Triangle{2, 3, 0});
        // KHR_mesh_quantization: normalized int16 positions.
        std::string qbin;
        for (const std::int16_t v : {0, 0, 0, 0, 32767, 0, 0, 0, 0, 32767, 0, 0})
            put(qbin, v);
        for (const std::uint16_t i : {0, 1, 2, 0})
            put(qbin, i);
        const std::string q = replaced(
            replaced(replaced(replaced(kTriangleJson, R"("componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0])",
                                       R"("componentType":5122,"normalized":true,"count":3,"type":"VEC3","min":[0,0,0],"max":[32767,32767,0])"),
                              R"("byteOffset":0,"byteLength":36})", R"("byteOffset":0,"byteLength":24,"byteStride":8})"),
                     R"("byteOffset":36,"byteLength":6})", R"("byteOffset":24,"byteLength":6})"),
            R"("buffers":[{"byteLength":44}])", R"("buffers":[{"byteLength":32}])");
        const IndexedMesh qm = read_glb_bytes(make_glb(q, qbin));
        CHECK(qm.positions[1] == Eigen::Vector3f(1, 0, 0));
        CHECK(qm.positions[2] == Eigen::Vector3f(0, 1, 0));
    }

    TEST_CASE("glTF reader: a .gltf with an external .bin, and with a data: URI")
    {
        const fs::path d = test::scratch_dir("export_gltf_ext");
        spit(d / "tri.bin", triangle_bin());
        spit(d / "tri.gltf",
             replaced(kTriangleJson, R"("buffers":[{"byteLength":44}])", R"("buffers":[{"byteLength":44,"uri":"tri.bin"}])"));
        CHECK(read_mesh(d / "tri.gltf").n_faces() == 1);
        // The same JSON from memory cannot reach the file.
        CHECK_THROWS_AS(read_mesh_from_memory(slurp(d / "tri.gltf"), MeshFormat::gltf, "mem.gltf"), InputError);
        spit(d / "missing.gltf", replaced(kTriangleJson, R"("buffers":[{"byteLength":44}])",
                                          R"("buffers":[{"byteLength":44,"uri":"nowhere.bin"}])"));
        try {
            read_mesh(d / "missing.gltf");
            FAIL("missing external buffer accepted");
        } catch (const InputError& e) {
            CHECK(std::string(e.what()).find("missing.gltf") != std::string::npos);
            CHECK(std::string(e.what()).find("nowhere.bin") != std::string::npos);
        }
        // The external file must have the declared size.
        spit(d / "short.bin", triangle_bin().substr(0, 20));
        spit(d / "short.gltf", replaced(kTriangleJson, R"("buffers":[{"byteLength":44}])",
                                        R"("buffers":[{"byteLength":44,"uri":"short.bin"}])"));
        CHECK_THROWS_AS(read_mesh(d / "short.gltf"), InputError);
        // data: URI (base64 of the 44 bytes).
        static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        const std::string raw = triangle_bin();
        std::string enc;
        for (std::size_t i = 0; i < raw.size(); i += 3) {
            std::uint32_t v = std::uint32_t(std::uint8_t(raw[i])) << 16;
            if (i + 1 < raw.size())
                v |= std::uint32_t(std::uint8_t(raw[i + 1])) << 8;
            if (i + 2 < raw.size())
                v |= std::uint8_t(raw[i + 2]);
            enc += b64[(v >> 18) & 63];
            enc += b64[(v >> 12) & 63];
            enc += i + 1 < raw.size() ? b64[(v >> 6) & 63] : '=';
            enc += i + 2 < raw.size() ? b64[v & 63] : '=';
        }
        const std::string inline_json =
            replaced(kTriangleJson, R"("buffers":[{"byteLength":44}])",
                     R"("buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" + enc + "\"}]");
        CHECK(read_mesh_from_memory(inline_json, MeshFormat::gltf, "inline.gltf").n_faces() == 1);
    }

    TEST_CASE("adversarial glTF / GLB input gets InputError naming the problem, never a crash")
    {
        const std::string bin = triangle_bin();
        const std::string good = make_glb(kTriangleJson, bin);
        REQUIRE(read_glb_bytes(good).n_faces() == 1);
        struct Case
        {
            const char* what;
            std::string bytes;
            const char* hint;
        };
        std::string deep = "[";
        for (int i = 0; i < 5000; ++i)
            deep += "[";
        const Case cases[] = {
            {"bad JSON", make_glb(R"({"asset":{"version":"2.0"},"meshes":[)", bin), "glTF"},
            {"no asset", make_glb(R"({"meshes":[]})", bin), "glTF"},
            {"index out of range", make_glb(kTriangleJson, triangle_bin(0, 1, 7)), "out of range"},
            {"accessor count beyond the view", make_glb(replaced(kTriangleJson, R"("count":3,"type":"VEC3")", R"("count":1000,"type":"VEC3")"), bin), "do not fit"},
            {"huge accessor count", make_glb(replaced(kTriangleJson, R"("count":3,"type":"VEC3")", R"("count":4294967296000,"type":"VEC3")"), bin), ""},
            {"view beyond the buffer", make_glb(replaced(kTriangleJson, R"("byteOffset":36,"byteLength":6)", R"("byteOffset":36,"byteLength":600)"), bin), ""},
            {"buffer beyond the BIN chunk", make_glb(replaced(kTriangleJson, R"("buffers":[{"byteLength":44}])", R"("buffers":[{"byteLength":4400}])"), bin), ""},
            {"lines", make_glb(replaced(kTriangleJson, R"("mode":4)", R"("mode":1)"), bin), "LINES"},
            {"points", make_glb(replaced(kTriangleJson, R"("mode":4)", R"("mode":0)"), bin), "POINTS"},
            {"no POSITION", make_glb(replaced(kTriangleJson, R"("POSITION":0)", R"("NORMAL":0)"), bin), "POSITION"},
            {"sparse", make_glb(replaced(kTriangleJson, R"("min":[0,0,0],"max":[1,1,0]})", R"("min":[0,0,0],"max":[1,1,0],"sparse":{"count":1,"indices":{"bufferView":1,"componentType":5123},"values":{"bufferView":0}}})"), bin), "sparse"},
            {"node cycle", make_glb(replaced(kTriangleJson, R"("nodes":[{"mesh":0}])", R"("nodes":[{"mesh":0,"children":[0]}])"), bin), ""},
            {"shared child", make_glb(replaced(kTriangleJson, R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}])", R"("scenes":[{"nodes":[0,1]}],"nodes":[{"children":[2]},{"children":[2]},{"mesh":0}])"), bin), "twice"},
            {"missing node", make_glb(replaced(kTriangleJson, R"("scenes":[{"nodes":[0]}])", R"("scenes":[{"nodes":[5]}])"), bin), ""},
            {"missing mesh", make_glb(replaced(kTriangleJson, R"("nodes":[{"mesh":0}])", R"("nodes":[{"mesh":3}])"), bin), ""},
            {"non-finite transform", make_glb(replaced(kTriangleJson, R"("nodes":[{"mesh":0}])", R"("nodes":[{"mesh":0,"scale":[1e308,1e308,1e308]}])"), bin), ""},
            {"indices not multiple of 3", make_glb(replaced(kTriangleJson, R"("componentType":5123,"count":3)", R"("componentType":5123,"count":2)"), bin), "multiple of 3"},
            {"float indices", make_glb(replaced(kTriangleJson, R"("componentType":5123,"count":3)", R"("componentType":5126,"count":1)"), bin), ""},
            {"deep JSON", make_glb(replaced(kTriangleJson, R"("asset":{"version":"2.0"})", R"("asset":{"version":"2.0","extras":)" + deep + "}"), bin), "deeper"},
            {"external URI in a GLB from memory", make_glb(replaced(kTriangleJson, R"("buffers":[{"byteLength":44}])", R"("buffers":[{"byteLength":44,"uri":"x.bin"}])"), ""), ""},
            {"bad magic", "glTX" + good.substr(4), "magic"},
            {"version 1", good.substr(0, 4) + u32le(1) + good.substr(8), "version"},
            {"length too big", good.substr(0, 8) + u32le(std::uint32_t(good.size() + 4)) + good.substr(12), "truncated"},
            {"JSON chunk too long", good.substr(0, 12) + u32le(100000) + good.substr(16), "truncated"},
            {"garbage", std::string("\x00\xff garbage", 10), ""},
        };
        for (const Case& c : cases) {
            CAPTURE(c.what);
            try {
                read_glb_bytes(c.bytes);
                FAIL("accepted");
            } catch (const InputError& e) {
                const std::string msg = e.what();
                CHECK(msg.rfind("test.glb: ", 0) == 0);
                CHECK_MESSAGE(msg.find(c.hint) != std::string::npos, msg);
            }
        }
        // Every truncation of a real export is refused cleanly.
        const std::string real = slurp(export_to("adv", "--levels 2 --no-bundle") / "level_2.glb");
        for (std::size_t n = 0; n < real.size(); n += (n < 64 ? 1 : 97)) {
            CAPTURE(n);
            CHECK_THROWS_AS(read_glb_bytes(real.substr(0, n)), InputError);
        }
        // Random byte flips: either a mesh with valid indices or InputError.
        std::mt19937 rng(7);
        for (int i = 0; i < 300; ++i) {
            std::string m = real;
            for (int k = 0; k < 4; ++k)
                m[rng() % m.size()] = char(rng());
            try {
                const IndexedMesh r = read_glb_bytes(m);
                for (const Triangle& t : r.triangles)
                    for (const auto v : t)
                        REQUIRE(v < r.n_vertices());
            } catch (const InputError&) {
            }
        }
    }

    TEST_CASE("adversarial .drc input gets InputError, never a crash")
    {
        const IndexedMesh level = level_mesh(2);
        const std::string good = encode_draco(level, area_weighted_normals(level)).bytes;
        REQUIRE(decode_draco(good, "x.drc").mesh.n_faces() == level.n_faces());
        const std::string bad[] = {"", "DRACO", "garbage that is not draco", std::string("DRACO\x02\x02\x01\x01\x00", 10),
                                   good.substr(0, good.size() / 2), good.substr(0, 12)};
        for (const std::string& b : bad) {
            CAPTURE(b.size());
            CHECK_THROWS_AS(read_mesh_from_memory(b, MeshFormat::drc, "bad.drc"), InputError);
        }
        for (std::size_t n = 0; n < good.size(); n += 7)
            CHECK_THROWS_AS(decode_draco(good.substr(0, n), "cut.drc"), InputError);
        std::mt19937 rng(11);
        for (int i = 0; i < 300; ++i) {
            std::string m = good;
            for (int k = 0; k < 3; ++k)
                m[5 + rng() % (m.size() - 5)] = char(rng());
            try {
                const DracoDecoded r = decode_draco(m, "flipped.drc");
                for (const Triangle& t : r.mesh.triangles)
                    for (const auto v : t)
                        REQUIRE(v < r.mesh.n_vertices());
            } catch (const InputError&) {
            }
        }
        // Counts out of proportion to the file are refused before Draco
        // allocates for them: a fuzzer's 78-byte file (bitstream "1.91")
        // made it allocate over 4 GiB.
        const std::string fuzzed("DRACO\x01[\x01\x01]\x01\x01q\xef\x01\x00"
                                 "4444444444444444444444R 4property444igit after '-0444444,0,1.0",
                                 78);
        auto message = [](const std::string& bytes) {
            try {
                decode_draco(bytes, "crafted.drc");
            } catch (const InputError& e) {
                return std::string(e.what());
            }
            return std::string("decoded");
        };
        CHECK(message(fuzzed).find("version 1.91 is not supported") != std::string::npos);
        // Edgebreaker, 2.2: traversal 0, 5 vertices, 2^30 triangles, in 20 bytes.
        const std::string huge("DRACO\x02\x02\x01\x01\x00\x00\x00\x05\x80\x80\x80\x80\x04\x00\x00\x00", 20);
        CHECK(message(huge).find("claims 1073741824 triangles") != std::string::npos);
        // Sequential, 2.2: 2^40 triangles.
        const std::string huge_seq("DRACO\x02\x02\x01\x00\x00\x00\x80\x80\x80\x80\x80\x20\x03\x00", 19);
        CHECK(message(huge_seq).find("claims 1099511627776 triangles") != std::string::npos);
        // Metadata is skipped to reach the counts: a good file with a file
        // metadata entry ("abc" = "xy") still decodes, to the same mesh.
        REQUIRE(good.size() > 11);
        REQUIRE(good[10] == '\0'); // no flags
        std::string with_metadata = good.substr(0, 11) + std::string("\x00\x01\x03" "abc" "\x02" "xy" "\x00", 10) + good.substr(11);
        with_metadata[10] = char(0x80); // METADATA_FLAG_MASK, high byte
        CHECK(decode_draco(with_metadata, "meta.drc").mesh.triangles == decode_draco(good, "x.drc").mesh.triangles);
        // Nesting deeper than 32 is refused, and so are counts the bytes cannot hold.
        std::string nested = good.substr(0, 11) + "\x00";
        for (int i = 0; i < 40; ++i)
            nested += std::string("\x00\x01\x01k", 4); // no entries, one nested element named "k"
        nested[10] = char(0x80);
        CHECK(message(nested).find("nested more than 32 deep") != std::string::npos);
        std::string many = good.substr(0, 11) + "\x00\xff\xff\xff\xff\x0f";
        many[10] = char(0x80);
        CHECK(message(many).find("truncated header") != std::string::npos);

        const fs::path d = test::scratch_dir("export_drc_bad");
        spit(d / "g.drc", "DRACO garbage");
        const Run r = cli("stats " + (d / "g.drc").string(), d);
        CHECK(r.code == 1);
        CHECK(r.err.find("g.drc") != std::string::npos);
    }

    TEST_CASE("normals are unit, area weighted and outward")
    {
        IndexedMesh m;
        m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {5, 5, 5}};
        m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
        const auto n = area_weighted_normals(m);
        for (const auto& v : n)
            CHECK(std::abs(v.norm() - 1.0f) < 1e-6f);
        CHECK(n[4] == Eigen::Vector3f::UnitZ()); // unreferenced
        // Vertex 3 touches the big slanted face (area sqrt(3)/2) and two unit half-squares.
        const Eigen::Vector3f expect = (Eigen::Vector3f(1, 1, 1) + Eigen::Vector3f(0, -1, 0) + Eigen::Vector3f(-1, 0, 0)).normalized();
        CHECK(n[3].isApprox(expect, 1e-6f));
    }
}
