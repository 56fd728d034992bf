#include "texture/noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace sfft {
namespace {

namespace fs = std::filesystem;

// The reference tables: $SFFTRACE_SHARED, else shared/ beside the repository.
fs::path TablesDir() {
    const char* env = std::getenv("SFFTRACE_SHARED");
    const fs::path shared =
        env ? fs::path(env)
            : fs::path(__FILE__).parent_path().parent_path().parent_path() / ".." / "shared";
    return shared / "reference" / "tables";
}

// A tab-separated file with one header line.
struct Tsv {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;

    int Column(const std::string& name) const {
        for (size_t i = 0; i < header.size(); ++i)
            if (header[i] == name) return static_cast<int>(i);
        ADD_FAILURE() << "no column " << name;
        return 0;
    }
};

std::vector<std::string> SplitTabs(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream in(line);
    for (std::string field; std::getline(in, field, '\t');) out.push_back(field);
    return out;
}

bool ReadTsv(const std::string& name, Tsv* tsv) {
    std::ifstream in(TablesDir() / name);
    std::string line;
    if (!in || !std::getline(in, line)) return false;
    tsv->header = SplitTabs(line);
    while (std::getline(in, line))
        if (!line.empty()) tsv->rows.push_back(SplitTabs(line));
    return true;
}

double Number(const std::string& s) {
    return std::strtod(s.c_str(), nullptr);
}

#define SKIP_WITHOUT(file, tsv)                                         \
    if (!ReadTsv(file, &tsv))                                           \
    GTEST_SKIP() << "reference table " << (TablesDir() / file).string() \
                 << " not found (set SFFTRACE_SHARED to the shared/ directory)"

const NoiseTables& Tables() {
    static const NoiseTables tables;
    return tables;
}

// noise_tables.tsv as table name -> index -> value.
using Named = std::map<std::string, std::map<int, double>>;

Named ByTable(const Tsv& tsv) {
    Named out;
    for (const auto& row : tsv.rows) out[row[0]][std::atoi(row[1].c_str())] = Number(row[2]);
    return out;
}

TEST(Noise, GeneratorMatchesReference) {
    Tsv tsv;
    SKIP_WITHOUT("noise_tables.tsv", tsv);
    const auto expected = ByTable(tsv)["prand_after_psrand1"];
    ASSERT_EQ(expected.size(), 20u);
    ReferenceRandom random(1);
    for (const auto& [index, value] : expected) EXPECT_EQ(random.Next(), value) << "draw " << index;
}

TEST(Noise, TablesMatchReference) {
    Tsv tsv;
    SKIP_WITHOUT("noise_tables.tsv", tsv);
    const Named named = ByTable(tsv);
    const NoiseTables& t = Tables();
    auto check = [&](const std::string& table, size_t rows, auto value) {
        ASSERT_EQ(named.at(table).size(), rows) << table;
        for (const auto& [i, v] : named.at(table))
            EXPECT_EQ(value(i), v) << table << "[" << i << "]";
    };
    check("hash_table", 4096, [&](int i) { return double(t.HashTable()[i]); });
    check("random_table", 267, [&](int i) { return t.RandomTable()[i]; });
    check("sin_table", 60, [&](int i) { return t.SinTable()[i]; });
    check("wave_source_x", 10, [&](int i) { return t.WaveSources()[i].x; });
    check("wave_source_y", 10, [&](int i) { return t.WaveSources()[i].y; });
    check("wave_source_z", 10, [&](int i) { return t.WaveSources()[i].z; });
    check("wave_frequency", 10, [&](int i) { return t.WaveFrequencies()[i]; });
}

// Every column of noise.tsv, bit for bit.
TEST(Noise, ValuesMatchReference) {
    Tsv tsv;
    SKIP_WITHOUT("noise.tsv", tsv);
    ASSERT_EQ(tsv.rows.size(), 300u);
    const NoiseTables& t = Tables();
    // The fbm texture's weight for omega 0.2, lambda 2.5, as the texture computes it.
    const double w = std::pow(2.5, -0.5 - 0.2);
    EXPECT_EQ(w, 0.52655288173369497);
    auto triple = [](const std::string& prefix, const Vec3& v) {
        return std::vector<std::pair<std::string, double>>{
            {prefix + "_x", v.x}, {prefix + "_y", v.y}, {prefix + "_z", v.z}};
    };
    int compared = 0, exact = 0;
    for (const auto& row : tsv.rows) {
        const Vec3 p(Number(row[0]), Number(row[1]), Number(row[2]));
        std::vector<std::pair<std::string, double>> got = {
            {"noise", t.Noise(p)},     {"turbulence", t.Turbulence(p)},
            {"chaos6", t.Chaos(p, 6)}, {"marble", t.Marble(p)},
            {"chaos7", t.Chaos(p, 7)}, {"fbm_o0.2_l2.5_n5", t.Fbm(p, w, 2.5, 5)}};
        for (auto extra : {triple("noise3", t.Noise3(p)), triple("turbulence3", t.Turbulence3(p)),
                           triple("fbm3_o0.2_l2.5_n5", t.Fbm3(p, w, 2.5, 5))})
            got.insert(got.end(), extra.begin(), extra.end());
        for (const auto& [column, value] : got) {
            const double want = Number(row[tsv.Column(column)]);
            ++compared;
            exact += value == want;
            EXPECT_EQ(value, want)
                << column << " at (" << row[0] << ", " << row[1] << ", " << row[2] << ")";
        }
    }
    EXPECT_EQ(compared, 300 * 15);
    std::cout << "[          ] " << exact << " of " << compared << " values exact\n";
}

// The checks below do not use reference output.

TEST(Noise, Crc16CheckValue) {
    const std::string check = "123456789";  // the catalogue check value of CRC-16/ARC
    EXPECT_EQ(Crc16(reinterpret_cast<const unsigned char*>(check.data()), check.size()), 0xBB3D);
    // The doubles of i = 0 are all zero bytes, so the first random entry is 0/32768 - 1.
    EXPECT_EQ(Tables().RandomTable()[0], -1.0);
}

TEST(Noise, HashTableIsAPermutation) {
    std::vector<int> seen(NoiseTables::kHashSize, 0);
    for (int v : Tables().HashTable()) {
        ASSERT_GE(v, 0);
        ASSERT_LT(v, NoiseTables::kHashSize);
        ++seen[v];
    }
    for (int count : seen) EXPECT_EQ(count, 1);
}

// At a lattice point only corner 000 has weight, and its offsets are zero: noise is
// R[m]/2 + 1/2 and noise3 is (R[m], R[m+4], R[m+8])/2, with m from the 3-level hash.
TEST(Noise, LatticePointsUseOneTableEntry) {
    const NoiseTables& t = Tables();
    const auto& h = t.HashTable();
    const auto& r = t.RandomTable();
    for (const Vec3 p : {Vec3(0, 0, 0), Vec3(1, 2, 3), Vec3(-5, 7, -11), Vec3(4000, -300, 20)}) {
        auto cell = [](double c) { return static_cast<long>(c + 1073741823.0) & 4095; };
        const int m = h[h[h[cell(p.x)] ^ cell(p.y)] ^ cell(p.z)] & 255;
        EXPECT_EQ(t.Noise(p), std::fmin(1.0, std::fmax(0.0, 0.5 * r[m] + 0.5)));
        EXPECT_EQ(t.Noise3(p), 0.5 * Vec3(r[m], r[m + 4], r[m + 8]));
    }
}

TEST(Noise, OffsetSnapsNearLatticePlanes) {
    // Adding 2^30 - 1 before flooring quantises the fraction: -1e-9 lands on the plane x = 0.
    const NoiseTables& t = Tables();
    EXPECT_EQ(t.Noise(Vec3(-1e-9, 0.25, 0.5)), t.Noise(Vec3(0.0, 0.25, 0.5)));
    // Elsewhere the noise is continuous across cell faces.
    EXPECT_NEAR(t.Noise(Vec3(2.0 - 1e-6, 0.3, 0.4)), t.Noise(Vec3(2.0 + 1e-6, 0.3, 0.4)), 1e-5);
    EXPECT_LT(glm::length(t.Noise3(Vec3(0.3, -1e-6, 0.4)) - t.Noise3(Vec3(0.3, 1e-6, 0.4))), 1e-5);
}

TEST(Noise, RangeAndOctaves) {
    const NoiseTables& t = Tables();
    for (int i = 0; i < 1000; ++i) {
        const Vec3 p(std::sin(i * 1.7) * 50.0, std::cos(i * 0.3) * 50.0, i * 0.0137);
        const double n = t.Noise(p);
        EXPECT_GE(n, 0.0);
        EXPECT_LE(n, 1.0);
        if (i % 100 == 0) {
            EXPECT_EQ(t.Fbm(p, 0.7, 3.0, 1), n);
            EXPECT_EQ(t.Fbm(p, 0.7, 3.0, 0), n);
            EXPECT_EQ(t.Fbm(p, 0.5, 2.0, 2), n + 0.5 * t.Noise(2.0 * p));
            EXPECT_EQ(t.Fbm3(p, 0.5, 2.0, 2), t.Noise3(p) + 0.5 * t.Noise3(2.0 * p));
        }
    }
}

// Octaves of a huge frequency (FBM LAMBDA 1e5 over 100 octaves) reach coordinates beyond any
// integer and then infinity; the noise stays finite (it gave NaN pixels) and, its lattice being
// periodic, is unchanged by a shift of 4096 cells where the coordinate still has a fraction.
TEST(Noise, HugeAndInfiniteCoordinatesGiveFiniteNoise) {
    const NoiseTables& t = Tables();
    const double inf = std::numeric_limits<double>::infinity();
    for (const Vec3& p : {Vec3(1e300, 0.5, 0.25), Vec3(-1e19, 3.0, 1e30), Vec3(inf, 0.5, 0.25),
                          Vec3(-inf, inf, 0.0), Vec3(std::nan(""), 1.0, 2.0)}) {
        EXPECT_TRUE(std::isfinite(t.Noise(p))) << p.x;
        const Vec3 v = t.Noise3(p);
        EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) << p.x;
    }
    const Vec3 p(0.3, 0.6, 0.9);
    EXPECT_TRUE(std::isfinite(t.Fbm(p, 1e-5, 1e5, 100)));
    const Vec3 f = t.Fbm3(p, 1e-5, 1e5, 100);
    EXPECT_TRUE(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z));
    EXPECT_EQ(t.Noise(Vec3(0.3 + 4096.0 * 3, 0.6, 0.9)), t.Noise(Vec3(0.3, 0.6, 0.9)));
}

TEST(Noise, CycloidalTable) {
    const NoiseTables& t = Tables();
    for (int i = 0; i < NoiseTables::kSinSize; ++i)
        EXPECT_NEAR(t.SinTable()[i], std::sin(2.0 * M_PI * i / 1000.0), 1e-15);
    EXPECT_EQ(t.Cycloidal(0.25), 1.0);
    EXPECT_EQ(t.Cycloidal(-0.25), 1.0);  // of |v|
    EXPECT_EQ(t.Cycloidal(3.75), t.SinTable()[750]);
    EXPECT_EQ(t.Cycloidal(0.0009999), 0.0);  // no interpolation between entries
    for (const Vec3& s : t.WaveSources()) EXPECT_NEAR(glm::length(s), 1.0, 1e-15);
    for (double f : t.WaveFrequencies()) {
        EXPECT_GE(f, 0.0);
        EXPECT_LT(f, 1.0);
    }
}

}  // namespace
}  // namespace sfft
