// The meshres binary end to end: every bad-input case gets
// "meshres: error: FILE: ..." and a non-zero exit, outputs are atomic, and
// the JSON summaries carry the documented keys.

#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "tests/mesh_compare.h"
#include "tests/cli_run.h"
#include "tests/test_data.h"

#include <nlohmann/json.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sys/wait.h>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using Result = meshres::test::CliRun;
using meshres::test::slurp;
Result run(const std::string& args, const fs::path& dir) { return meshres::test::cli(args, dir); }
void write(const fs::path& p, const std::string& s) { meshres::test::spit(p, s); }

// What stats --json should say about `m`, computed here from the triangles
// alone (not by core/metrics), and compared key by key.
void check_stats_json(const nlohmann::json& j, const meshres::IndexedMesh& m)
{
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    double min_angle = 180;
    for (const auto& t : m.triangles)
        for (int i = 0; i < 3; ++i)
        {
            edges.insert(std::minmax(t[i], t[(i + 1) % 3]));
            const Eigen::Vector3d p = m.positions[t[i]].cast<double>(), a = m.positions[t[(i + 1) % 3]].cast<double>(),
                                  b = m.positions[t[(i + 2) % 3]].cast<double>();
            const double c = (a - p).normalized().dot((b - p).normalized());
            min_angle = std::min(min_angle, std::acos(std::clamp(c, -1.0, 1.0)) * 180 / M_PI);
        }
    std::vector<double> len;
    for (const auto& [u, v] : edges)
        len.push_back((m.positions[u].cast<double>() - m.positions[v].cast<double>()).norm());
    std::sort(len.begin(), len.end());
    const std::size_t n = len.size();
    double mean = 0;
    for (const double l : len)
        mean += l / double(n);
    // a quantile is somewhere between the two sorted values around it
    auto within = [&](double got, double q) {
        const double at = q * double(n - 1);
        return got >= len[std::size_t(std::floor(at))] * (1 - 1e-6) && got <= len[std::size_t(std::ceil(at))] * (1 + 1e-6);
    };
    const auto [lo, hi] = meshres::position_bounds(m.positions);
    CHECK(j["vertices"] == m.n_vertices());
    CHECK(j["faces"] == m.n_faces());
    CHECK(j["edges"] == n);
    CHECK(j["euler"] == std::int64_t(m.n_vertices()) - std::int64_t(n) + std::int64_t(m.n_faces()));
    CHECK(within(j["resolution"], 0.5));
    CHECK(within(j["q1"], 0.25));
    CHECK(within(j["q3"], 0.75));
    CHECK(j["spread"].get<double>() == doctest::Approx(j["q3"].get<double>() - j["q1"].get<double>()).epsilon(1e-9));
    CHECK(j["iqr_over_median"].get<double>() ==
          doctest::Approx(j["spread"].get<double>() / j["resolution"].get<double>()).epsilon(1e-9));
    CHECK(j["min_edge"].get<double>() == doctest::Approx(len.front()).epsilon(1e-6));
    CHECK(j["max_edge"].get<double>() == doctest::Approx(len.back()).epsilon(1e-6));
    CHECK(j["mean_edge"].get<double>() == doctest::Approx(mean).epsilon(1e-6));
    CHECK(j["min_angle_deg"].get<double>() == doctest::Approx(min_angle).epsilon(1e-5));
    CHECK(j["bbox_diagonal"].get<double>() == doctest::Approx((hi - lo).cast<double>().norm()).epsilon(1e-6));
}

const char* kTetraOff = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n";

} // namespace

TEST_SUITE("cli")
{
    TEST_CASE("bad input gets a clear error naming the file, and no output")
    {
        const fs::path d = meshres::test::scratch_dir("cli_bad");
        struct Case
        {
            std::string name, content, hint;
        };
        const Case cases[] = {
            {"garbage.off", std::string("\x01\x02garbage\xff", 11), ""},
            {"truncated.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n", ""},
            {"badindex.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "line"},
            {"nan.off", "OFF\n3 1 0\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line"},
            {"inf.obj", "v 1e999 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line"},
            {"zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line"},
            {"negative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -9\n", "line"},
            {"hugecount.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2147483647\nproperty float x\n"
                              "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
                              "vertex_indices\nend_header\n\x01\x02",
             ""},
            {"empty.stl", "", ""},
        };
        for (const auto& c : cases)
        {
            CAPTURE(c.name);
            const fs::path in = d / c.name;
            write(in, c.content);
            const fs::path out = d / ("out_" + c.name + ".ply");
            const Result r = run("normalize " + in.string() + " -o " + out.string(), d);
            CHECK(r.code != 0);
            CHECK(r.err.find("meshres: error: ") != std::string::npos);
            CHECK(r.err.find(in.string()) != std::string::npos);
            if (!c.hint.empty())
                CHECK(r.err.find(c.hint) != std::string::npos);
            CHECK(!fs::exists(out));
        }
        // missing file, directory, unknown extension
        CHECK(run("stats " + (d / "missing.off").string(), d).code != 0);
        const Result dir = run("stats " + d.string(), d);
        CHECK(dir.code != 0);
        CHECK(dir.err.find("meshres: error: ") != std::string::npos);
        write(d / "mesh.xyz", "1 2 3\n");
        const Result ext = run("stats " + (d / "mesh.xyz").string(), d);
        CHECK(ext.code != 0);
        CHECK(ext.err.find("mesh.xyz") != std::string::npos);
    }

    TEST_CASE("an unknown command is named, with the commands there are")
    {
        const fs::path d = meshres::test::scratch_dir("cli_unknown");
        const Result r = run("bogus x.off", d);
        CHECK(r.code != 0);
        CHECK(r.err.find("unknown command 'bogus'") != std::string::npos);
        for (const char* name : {"normalize", "build", "extract", "export"})
            CHECK(r.err.find(name) != std::string::npos);
        const Result none = run("", d);
        CHECK(none.code != 0);
        CHECK(none.err.find("subcommand is required") != std::string::npos);
        CHECK(run("--version", d).code == 0);
    }

    TEST_CASE("a target the mesh cannot take is refused naming the mesh")
    {
        const fs::path d = meshres::test::scratch_dir("cli_target");
        const std::string sample = (meshres::test::samples_dir() / "fandisk.off").string();
        for (const std::string& cmd : {"normalize " + sample + " -o " + (d / "out.ply").string(),
                                      "build " + sample + " -o " + (d / "out.mrs").string(),
                                      "hierarchy " + sample + " --out-dir " + (d / "levels").string()})
        {
            CAPTURE(cmd);
            const Result r = run(cmd + " --resolution 0.05x", d); // 20 times below its median
            CHECK(r.code == 2);
            CHECK(r.err.find("meshres: error: " + sample + ": resolution (L0)") != std::string::npos);
            CHECK(r.err.find("refine in steps") != std::string::npos);
            CHECK_FALSE(fs::exists(d / "out.ply"));
            CHECK_FALSE(fs::exists(d / "out.mrs"));
        }
    }

    TEST_CASE("a failed run leaves an existing output untouched and no temporary files")
    {
        const fs::path d = meshres::test::scratch_dir("cli_atomic");
        write(d / "bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
        write(d / "out.ply", "precious");
        const Result r = run("normalize " + (d / "bad.off").string() + " -o " + (d / "out.ply").string(), d);
        CHECK(r.code != 0);
        CHECK(slurp(d / "out.ply") == "precious");
        std::size_t files = 0;
        for ([[maybe_unused]] const auto& e : fs::directory_iterator(d))
            ++files;
        CHECK(files == 4); // bad.off, out.ply, stdout.txt, stderr.txt

        // unwritable destination directory
        write(d / "tet.off", kTetraOff);
        const Result w = run("normalize " + (d / "tet.off").string() + " -o /nonexistent_dir/x.ply", d);
        CHECK(w.code != 0);
        CHECK(w.err.find("/nonexistent_dir") != std::string::npos);
        // outputs of several files replace theirs together: a histogram that
        // cannot be written leaves the mesh output as it was
        const Result h = run("normalize " + (d / "tet.off").string() + " -o " + (d / "out.ply").string() +
                                 " --histogram /nonexistent_dir/h.svg -q",
                             d);
        CHECK(h.code != 0);
        CHECK(h.err.find("/nonexistent_dir/h.svg") != std::string::npos);
        CHECK(slurp(d / "out.ply") == "precious");
        // and hierarchy writes no level when a later file fails
        const fs::path hd = d / "levels";
        fs::create_directories(hd / "level_1.json");
        const Result hr = run("hierarchy " + (meshres::test::samples_dir() / "fandisk.off").string() + " --out-dir " +
                                  hd.string() + " --levels 2 -q",
                              d);
        CHECK(hr.code != 0);
        CHECK(hr.err.find("level_1.json") != std::string::npos);
        CHECK(!fs::exists(hd / "level_0.ply"));
        CHECK(!fs::exists(hd / "hierarchy.json"));
        std::size_t left = 0;
        for ([[maybe_unused]] const auto& e : fs::directory_iterator(hd))
            ++left;
        CHECK(left == 1); // the directory in the way, no temporary
    }

    TEST_CASE("normalize and stats --json report the documented keys")
    {
        const fs::path d = meshres::test::scratch_dir("cli_json");
        const fs::path sample = meshres::test::samples_dir() / "fandisk.off";
        REQUIRE(fs::exists(sample));
        const Result n = run("normalize " + sample.string() + " -o " + (d / "n.ply").string() +
                                 " --resolution 2x --max-shape-change 0.1% --json -q --histogram " +
                                 (d / "h.svg").string(),
                             d);
        REQUIRE(n.code == 0);
        for (const char* key : {"splits", "collapses", "seconds", "resolution_before", "resolution_after",
                                "spread_before", "spread_after"})
            CHECK(n.out.find(std::string("\"") + key + "\"") != std::string::npos);
        CHECK(slurp(d / "h.svg").find("<svg") != std::string::npos);
        const Result s = run("stats " + (d / "n.ply").string() + " --json --ref " + sample.string(), d);
        REQUIRE(s.code == 0);
        for (const char* key : {"vertices", "faces", "edges", "boundary_loops", "components", "euler", "resolution",
                                "spread", "q1", "q3", "min_edge", "max_edge", "min_angle_deg", "hausdorff",
                                "hausdorff_relative"})
            CHECK(s.out.find(std::string("\"") + key + "\"") != std::string::npos);

        // determinism through the CLI: byte-identical files
        const Result n2 = run("normalize " + sample.string() + " -o " + (d / "n2.ply").string() + " -q", d);
        REQUIRE(n2.code == 0);
        CHECK(slurp(d / "n.ply") == slurp(d / "n2.ply"));
    }

    TEST_CASE("stats and hierarchy --json values agree with the meshes they describe")
    {
        const fs::path d = meshres::test::scratch_dir("cli_json_values");
        const fs::path sample = meshres::test::samples_dir() / "fandisk.off";
        REQUIRE(fs::exists(sample));
        const meshres::IndexedMesh input = meshres::read_mesh(sample);
        const Result self = run("stats " + sample.string() + " --json --ref " + sample.string(), d);
        REQUIRE(self.code == 0);
        const nlohmann::json s = nlohmann::json::parse(self.out);
        check_stats_json(s, input);
        // fandisk is one closed sphere-like surface
        CHECK(s["boundary_loops"] == 0);
        CHECK(s["components"] == 1);
        CHECK(s["genus"] == 0);
        CHECK(s["hausdorff"].get<double>() <= 1e-12);

        REQUIRE(run("hierarchy " + sample.string() + " --out-dir " + (d / "h").string() + " --levels 3 -q", d).code == 0);
        const nlohmann::json all = nlohmann::json::parse(slurp(d / "h" / "hierarchy.json"));
        REQUIRE(all["levels"].size() == 3);
        const nlohmann::json& l0 = all["levels"][0];
        CHECK(l0["resolution_target"].get<double>() ==
              doctest::Approx(2 * s["resolution"].get<double>()).epsilon(1e-9)); // the default L0 is 2x
        for (int k = 0; k < 3; ++k)
        {
            CAPTURE(k);
            const fs::path ply = d / "h" / ("level_" + std::to_string(k) + ".ply");
            const nlohmann::json j = nlohmann::json::parse(slurp(d / "h" / ("level_" + std::to_string(k) + ".json")));
            CHECK(j == all["levels"][k]);
            CHECK(j["level"] == k);
            const meshres::IndexedMesh level = meshres::read_mesh(ply);
            check_stats_json(j, level);
            // the paper's §4 schedule: L0 and LD double, C_k = 4^k C_0, each
            // level within its bound of the input, as measured on the file
            const double scale = std::ldexp(1.0, k);
            CHECK(j["resolution_target"].get<double>() ==
                  doctest::Approx(scale * l0["resolution_target"].get<double>()).epsilon(1e-12));
            CHECK(j["spread_target"].get<double>() ==
                  doctest::Approx(j["resolution_target"].get<double>() / 2).epsilon(1e-12));
            CHECK(j["max_shape_change"].get<double>() ==
                  doctest::Approx(scale * scale * l0["max_shape_change"].get<double>()).epsilon(1e-12));
            CHECK(j["shape_change_bound"].get<double>() <= j["max_shape_change"].get<double>());
            CHECK(j["hausdorff_to_input"].get<double>() <= j["max_shape_change"].get<double>());
            const meshres::HausdorffResult hd = meshres::hausdorff(level, input);
            CHECK(j["hausdorff_to_input"].get<double>() == doctest::Approx(hd.distance).epsilon(1e-6));
            if (k > 0)
                CHECK(j["resolution"].get<double>() > all["levels"][k - 1]["resolution"].get<double>());
        }
    }

    TEST_CASE("sample generates every kind and bad arguments are refused")
    {
        const fs::path d = meshres::test::scratch_dir("cli_sample");
        for (const char* kind : {"cube", "blob", "range", "terrain", "sphere"})
        {
            CAPTURE(kind);
            const Result r = run(std::string("sample ") + kind + " -n 2000 -o " + (d / (std::string(kind) + ".ply")).string(), d);
            CHECK(r.code == 0);
            CHECK(fs::file_size(d / (std::string(kind) + ".ply")) > 1000);
        }
        CHECK(run("sample teapot -o " + (d / "t.ply").string(), d).code != 0);
        write(d / "tet.off", kTetraOff);
        CHECK(run("normalize " + (d / "tet.off").string() + " -o " + (d / "o.ply").string() + " --resolution abc", d)
                  .code != 0);
        CHECK(run("normalize " + (d / "tet.off").string() + " -o " + (d / "o.ply").string() + " --resolution 1%", d)
                  .code != 0);
    }

    TEST_CASE("hierarchy writes each level with stats and histogram")
    {
        const fs::path d = meshres::test::scratch_dir("cli_hierarchy");
        const fs::path sample = meshres::test::samples_dir() / "fandisk.off";
        const Result r = run("hierarchy " + sample.string() + " --out-dir " + (d / "h").string() + " --levels 3 -q", d);
        REQUIRE(r.code == 0);
        for (int k = 0; k < 3; ++k)
        {
            const std::string base = (d / "h" / ("level_" + std::to_string(k))).string();
            CHECK(fs::file_size(base + ".ply") > 1000);
            CHECK(slurp(base + ".svg").find("median = ") != std::string::npos);
            const std::string j = slurp(base + ".json");
            for (const char* key : {"\"resolution\"", "\"hausdorff_to_input\"", "\"max_shape_change\""})
                CHECK(j.find(key) != std::string::npos);
        }
        CHECK(fs::exists(d / "h" / "hierarchy.json"));
        // Coarse rounds change the coarse levels only.
        REQUIRE(run("hierarchy " + sample.string() + " --out-dir " + (d / "h5").string() +
                        " --levels 3 --coarse-rounds 5 -q",
                    d)
                    .code == 0);
        CHECK(slurp(d / "h5" / "level_0.ply") == slurp(d / "h" / "level_0.ply"));
        CHECK(slurp(d / "h5" / "level_1.ply") != slurp(d / "h" / "level_1.ply"));
        CHECK(run("hierarchy " + sample.string() + " --out-dir " + (d / "h").string() + " --levels 0", d).code != 0);
    }

    TEST_CASE("build, info and extract a stream; a truncated stream needs --allow-partial")
    {
        const fs::path d = meshres::test::scratch_dir("cli_stream");
        const fs::path sample = meshres::test::samples_dir() / "three_peaks.off";
        const std::string mrs = (d / "s.mrs").string();
        REQUIRE(run("build " + sample.string() + " -o " + mrs + " --levels 3 -q", d).code == 0);
        // A stream named as a mesh, or over its own input, is refused before
        // the build; the input is untouched.
        fs::copy_file(sample, d / "in.off");
        const auto as_mesh = run("build " + (d / "in.off").string() + " -o " + (d / "in.off").string() + " -q", d);
        CHECK(as_mesh.code != 0);
        CHECK(as_mesh.err.find("name it .mrs") != std::string::npos);
        CHECK(slurp(d / "in.off") == slurp(sample));
        // extract does not replace its stream, even as a .gltf's .bin
        fs::copy_file(mrs, d / "s.bin");
        const auto over_input = run("extract " + (d / "s.bin").string() + " -o " + (d / "s.gltf").string() + " -q", d);
        CHECK(over_input.code != 0);
        CHECK(over_input.err.find("would replace the input stream") != std::string::npos);
        CHECK(slurp(d / "s.bin") == slurp(mrs));
        // splits and collapses only: fewer records, a smaller stream
        REQUIRE(run("build " + sample.string() + " -o " + (d / "r1.mrs").string() + " --levels 3 --rounds 1 -q", d)
                    .code == 0);
        CHECK(fs::file_size(d / "r1.mrs") < 0.97 * fs::file_size(mrs)); // measured 0.938
        // flips and relaxation at the coarse levels too: more records to undo
        REQUIRE(run("build " + sample.string() + " -o " + (d / "c5.mrs").string() + " --levels 3 --coarse-rounds 5 -q",
                    d)
                    .code == 0);
        CHECK(fs::file_size(d / "c5.mrs") > 1.02 * fs::file_size(mrs)); // measured 1.052
        // tile by tile: another order of the same records, the same input at the end
        REQUIRE(run("build " + sample.string() + " -o " + (d / "t.mrs").string() + " --levels 3 --tile-vertices 64 -q",
                    d)
                    .code == 0);
        CHECK(slurp(d / "t.mrs") != slurp(mrs));
        // half-edge collapses: a smaller stream, the same input at the end
        REQUIRE(run("build " + sample.string() + " -o " + (d / "e.mrs").string() + " --levels 3 --placement endpoint -q",
                    d)
                    .code == 0);
        CHECK(fs::file_size(d / "e.mrs") < 0.8 * fs::file_size(mrs)); // measured 0.684
        CHECK(run("info " + (d / "e.mrs").string() + " --json", d).out.find("\"split_modes\": true") != std::string::npos);
        CHECK(run("info " + mrs + " --json", d).out.find("\"split_modes\": false") != std::string::npos);
        // hybrid: mostly half-edge collapses, also smaller
        REQUIRE(run("build " + sample.string() + " -o " + (d / "h.mrs").string() + " --levels 3 --placement hybrid -q",
                    d)
                    .code == 0);
        CHECK(fs::file_size(d / "h.mrs") < 0.85 * fs::file_size(mrs)); // measured 0.753
        CHECK(run("info " + (d / "h.mrs").string() + " --json", d).out.find("\"split_modes\": true") != std::string::npos);
        // quantized: kept vertices by equation 4 inverted (the default) or,
        // --fast-replay, by the mirror image: a larger stream, the same states
        REQUIRE(run("build " + sample.string() + " -o " + (d / "q.mrs").string() + " --levels 3 --quantize 14 -q", d)
                    .code == 0);
        REQUIRE(run("build " + sample.string() + " -o " + (d / "f.mrs").string() +
                        " --levels 3 --quantize 14 --fast-replay -q",
                    d)
                    .code == 0);
        CHECK(fs::file_size(d / "q.mrs") < 0.93 * fs::file_size(d / "f.mrs")); // measured 0.861
        CHECK(run("info " + (d / "q.mrs").string() + " --json", d).out.find("\"kept_prediction\": \"equation4\"") !=
              std::string::npos);
        CHECK(run("info " + (d / "f.mrs").string() + " --json", d).out.find("\"kept_prediction\": \"mirror\"") !=
              std::string::npos);
        CHECK(run("info " + (d / "q.mrs").string() + " --json", d).out.find("\"right_wing\": \"opposite\"") !=
              std::string::npos);
        CHECK(run("info " + (d / "f.mrs").string() + " --json", d).out.find("\"right_wing\": \"offset\"") !=
              std::string::npos);
        CHECK(run("info " + (d / "f.mrs").string(), d).out.find("--fast-replay") != std::string::npos);
        REQUIRE(run("extract " + (d / "q.mrs").string() + " -o " + (d / "q.ply").string() + " --level 1 -q", d).code ==
                0);
        REQUIRE(run("extract " + (d / "f.mrs").string() + " -o " + (d / "f.ply").string() + " --level 1 -q", d).code ==
                0);
        CHECK(meshres::test::canonical(meshres::read_mesh(d / "q.ply")) ==
              meshres::test::canonical(meshres::read_mesh(d / "f.ply")));
        const Result fast_lossless =
            run("build " + sample.string() + " -o " + (d / "fl.mrs").string() + " --fast-replay -q", d);
        CHECK(fast_lossless.code != 0);
        CHECK(fast_lossless.err.find("--quantize") != std::string::npos);
        CHECK(!fs::exists(d / "fl.mrs"));
        const Result sideways =
            run("build " + sample.string() + " -o " + (d / "x.mrs").string() + " --placement sideways -q", d);
        CHECK(sideways.code != 0);
        CHECK(sideways.err.find("--placement") != std::string::npos);
        CHECK(!fs::exists(d / "x.mrs"));
        for (const char* rounds : {"--rounds 0", "--coarse-rounds 0"})
        {
            CAPTURE(rounds);
            const Result zero = run("build " + sample.string() + " -o " + (d / "z.mrs").string() + " " + rounds, d);
            CHECK(zero.code != 0);
            CHECK(zero.err.find(std::string(rounds).substr(0, std::string(rounds).size() - 2)) != std::string::npos);
            CHECK(!fs::exists(d / "z.mrs"));
        }
        const Result negative =
            run("build " + sample.string() + " -o " + (d / "n.mrs").string() + " --tile-vertices -5 -q", d);
        CHECK(negative.code != 0);
        CHECK(negative.err.find("--tile-vertices") != std::string::npos);
        CHECK(!fs::exists(d / "n.mrs"));
        REQUIRE(run("extract " + (d / "t.mrs").string() + " -o " + (d / "t.off").string() + " -q", d).code == 0);
        REQUIRE(run("extract " + (d / "e.mrs").string() + " -o " + (d / "e.off").string() + " -q", d).code == 0);
        REQUIRE(run("extract " + mrs + " -o " + (d / "s.off").string() + " -q", d).code == 0);
        CHECK(meshres::test::canonical(meshres::read_mesh(d / "t.off")) ==
              meshres::test::canonical(meshres::read_mesh(d / "s.off")));
        CHECK(meshres::test::canonical(meshres::read_mesh(d / "e.off")) ==
              meshres::test::canonical(meshres::read_mesh(d / "s.off")));
        const Result info = run("info " + mrs + " --json", d);
        REQUIRE(info.code == 0);
        CHECK(info.out.find("\"bits_per_vertex\"") != std::string::npos);
        CHECK(info.out.find("\"input\"") != std::string::npos);
        REQUIRE(run("extract " + mrs + " -o " + (d / "full.off").string() + " -q", d).code == 0);
        CHECK(slurp(d / "full.off").size() > 1000);
        REQUIRE(run("extract " + mrs + " -o " + (d / "l1.ply").string() + " --level 1 -q", d).code == 0);
        CHECK(run("extract " + mrs + " -o " + (d / "l9.ply").string() + " --level 9 -q", d).code != 0);
        // a prefix: refused by default, the finest complete state with --allow-partial
        const std::string bytes = slurp(mrs);
        write(d / "part.mrs", bytes.substr(0, bytes.size() / 2));
        const Result part = run("extract " + (d / "part.mrs").string() + " -o " + (d / "p.ply").string(), d);
        CHECK(part.code != 0);
        CHECK(part.err.find("--allow-partial") != std::string::npos);
        CHECK(!fs::exists(d / "p.ply"));
        CHECK(run("extract " + (d / "part.mrs").string() + " -o " + (d / "p.ply").string() + " --allow-partial -q", d)
                  .code == 0);
        CHECK(fs::exists(d / "p.ply"));
        // info describes a prefix, and exits non-zero unless told it is one
        const Result info_part = run("info " + (d / "part.mrs").string(), d);
        CHECK(info_part.code != 0);
        CHECK(info_part.out.find("(incomplete)") != std::string::npos);
        CHECK(info_part.err.find("--allow-partial") != std::string::npos);
        CHECK(run("info " + (d / "part.mrs").string() + " --allow-partial", d).code == 0);
        // an error target no state present meets: the bound printed as given, and the file named
        const Result tight = run("extract " + (d / "part.mrs").string() + " -o " + (d / "t9.ply").string() +
                                     " --max-error 1e-9 --allow-partial -q",
                                 d);
        CHECK(tight.code != 0);
        CHECK(tight.err.find("part.mrs: no state of the stream has an error bound of at most 1e-09 (the smallest is ") !=
              std::string::npos);
        CHECK(!fs::exists(d / "t9.ply"));
        // bytes after the last block: a damaged file, refused unless told to use the states present
        write(d / "tail.mrs", bytes + "tail");
        const Result tail = run("extract " + (d / "tail.mrs").string() + " -o " + (d / "tail.off").string(), d);
        CHECK(tail.code != 0);
        CHECK(tail.err.find("tail.mrs") != std::string::npos);
        CHECK(tail.err.find("4 bytes after the last block") != std::string::npos);
        CHECK(!fs::exists(d / "tail.off"));
        CHECK(run("info " + (d / "tail.mrs").string(), d).code != 0);
        CHECK(run("extract " + (d / "tail.mrs").string() + " -o " + (d / "tail.off").string() + " --allow-partial -q",
                  d).code == 0);
        CHECK(slurp(d / "tail.off") == slurp(d / "full.off"));
        write(d / "junk.mrs", "not a stream at all, just text");
        const Result junk = run("info " + (d / "junk.mrs").string(), d);
        CHECK(junk.code != 0);
        CHECK(junk.err.find("junk.mrs") != std::string::npos);
    }
}
