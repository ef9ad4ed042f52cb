// The lane gathers and transposes the contact and bond loops use (firn/lanes.hpp): each lane
// must get exactly its own element, the last element of a padded array included.
#include <firn/lanes.hpp>

#include <catch2/catch.hpp>

using firn::Index;
using firn::Lane;
using firn::lanes;
using firn::Vec3;
using firn::Vec3Array;
using firn::Vec3L;

namespace {
Vec3 numbered(int i) { return Vec3(10.0 * i + 1.0, 10.0 * i + 2.0, 10.0 * i + 3.0); }
}  // namespace

TEST_CASE("gather_vec3s and gather_lanes give each lane its own element, the last one included") {
  Vec3Array v;
  std::vector<double> s;
  for (int i = 0; i < 7; ++i) {
    v.push_back(numbered(i));
    s.push_back(0.5 * i);
  }
  const Index index[lanes] = {6, 0, 3, 6};  // the last element, twice
  const Vec3L g = firn::gather_vec3s(v.data(), index);
  const Lane d = firn::gather_lanes(s.data(), index);
  for (int l = 0; l < lanes; ++l) {
    CHECK(g.at(l) == v[static_cast<std::size_t>(index[l])]);
    CHECK(d[l] == s[static_cast<std::size_t>(index[l])]);
  }
}

TEST_CASE("load_vec3_run and store_vec3_run transpose four consecutive vectors both ways") {
  std::vector<Vec3> v;
  for (int i = 0; i < 6; ++i) v.push_back(numbered(i));
  const Vec3L run = firn::load_vec3_run(&v[1]);
  for (int l = 0; l < lanes; ++l) CHECK(run.at(l) == v[static_cast<std::size_t>(l) + 1]);

  std::vector<Vec3> out(6, Vec3::Constant(-1.0));
  firn::store_vec3_run(&out[1], run);
  CHECK(out[0] == Vec3::Constant(-1.0));  // its neighbours are untouched
  CHECK(out[5] == Vec3::Constant(-1.0));
  for (int l = 0; l < lanes; ++l) CHECK(out[static_cast<std::size_t>(l) + 1] == v[static_cast<std::size_t>(l) + 1]);

  double scalars[6] = {0, 1, 2, 3, 4, 5};
  const Lane r = firn::load_run(scalars + 1);
  for (int l = 0; l < lanes; ++l) CHECK(r[l] == scalars[l + 1]);
  firn::store_run(scalars + 2, r);
  CHECK(scalars[1] == 1.0);
  CHECK(scalars[2] == 1.0);
  CHECK(scalars[5] == 4.0);
}

TEST_CASE("lane_bits, lane_sets and the flag bits agree with a lane-by-lane count for every mask") {
  for (unsigned bits = 0; bits < (1u << lanes); ++bits) {
    firn::LaneMask m{};
    std::uint8_t flags[lanes + 1];
    for (int l = 0; l < lanes; ++l) {
      m[l] = (bits >> l & 1u) ? -1 : 0;  // as a comparison sets it
      flags[l] = static_cast<std::uint8_t>(bits >> l & 1u);
    }
    flags[lanes] = 7;  // past the flags: never read as one, never written
    CHECK(firn::lane_bits(m) == bits);
    const firn::LaneSet& set = firn::lane_sets[bits];
    int count = 0;
    for (int l = 0; l < lanes; ++l)
      if (bits >> l & 1u) CHECK(set.lane[count++] == l);
    CHECK(set.count == count);
    for (int n = 0; n <= lanes; ++n) {
      const unsigned first_n = bits & ((1u << n) - 1);
      CHECK(firn::load_flag_bits(flags, n) == first_n);
      std::uint8_t out[lanes + 1] = {9, 9, 9, 9, 9};
      firn::store_flag_bits(out, n, bits);
      for (int l = 0; l <= lanes; ++l) CHECK(out[l] == (l < n ? flags[l] : 9));
    }
  }
}

TEST_CASE("the 8-lane gathers, lane bits, lane sets and flag bits of the AVX-512 contact loops") {
  constexpr int w = firn::wide_lanes;
  Vec3Array v;
  std::vector<double> s;
  for (int i = 0; i < 11; ++i) {
    v.push_back(numbered(i));
    s.push_back(0.5 * i);
  }
  const Index index[w] = {10, 0, 3, 10, 7, 2, 9, 1};  // the last element, twice
  const firn::Vec3Of<w> g = firn::gather_vec3s<w>(v.data(), index);
  const firn::LaneOf<w> d = firn::gather_lanes<w>(s.data(), index);
  for (int l = 0; l < w; ++l) {
    CHECK(g.at(l) == v[static_cast<std::size_t>(index[l])]);
    CHECK(d[l] == s[static_cast<std::size_t>(index[l])]);
  }

  for (unsigned bits = 0; bits < (1u << w); ++bits) {
    firn::LaneMaskOf<w> m{};
    std::uint8_t flags[w + 1];
    for (int l = 0; l < w; ++l) {
      m[l] = (bits >> l & 1u) ? -1 : 0;
      flags[l] = static_cast<std::uint8_t>(bits >> l & 1u);
    }
    flags[w] = 7;
    REQUIRE(firn::lane_bits(m) == bits);
    const firn::LaneSetOf<w>& set = firn::lane_set_table<w>[bits];
    int count = 0;
    for (int l = 0; l < w; ++l)
      if (bits >> l & 1u) REQUIRE(set.lane[count++] == l);
    REQUIRE(set.count == count);
    for (int n = 0; n <= w; ++n) {
      REQUIRE(firn::load_flag_bits<w>(flags, n) == (bits & ((1u << n) - 1)));
      std::uint8_t out[w + 1];
      for (auto& o : out) o = 9;
      firn::store_flag_bits<w>(out, n, bits);
      for (int l = 0; l <= w; ++l) REQUIRE(out[l] == (l < n ? flags[l] : 9));
    }
  }
}

TEST_CASE("rows of 4 and 6 doubles go into 8 lanes and back, each lane its own row") {
  double data[8][7];
  for (int l = 0; l < 8; ++l)
    for (int c = 0; c < 7; ++c) data[l][c] = 100.0 * l + c;  // c = 6: past the row, never written
  const int order[8] = {5, 0, 7, 2, 2, 6, 1, 3};  // rows in any order, one twice (read only)
  const double* rows[8];
  for (int l = 0; l < 8; ++l) rows[l] = data[order[l]];

  firn::LaneOf<8> v[4];
  firn::load_rows_of_4(rows, v);
  for (int l = 0; l < 8; ++l)
    for (int c = 0; c < 4; ++c) CHECK(v[c][l] == data[order[l]][c]);

  firn::Vec3Of<8> a, b;
  firn::load_rows_of_6(rows, a, b);
  for (int l = 0; l < 8; ++l) {
    CHECK(a.at(l) == Vec3(data[order[l]][0], data[order[l]][1], data[order[l]][2]));
    CHECK(b.at(l) == Vec3(data[order[l]][3], data[order[l]][4], data[order[l]][5]));
  }

  firn::LaneOf<8> r[4];
  firn::rows_of_8(v[0], v[1], v[2], v[3], r);
  for (int l = 0; l < 8; ++l) {
    const firn::Lane row = firn::row_of_8(r, l);
    for (int c = 0; c < 4; ++c) CHECK(row[c] == data[order[l]][c]);
  }

  double out[8][7];
  for (auto& row : out)
    for (double& x : row) x = -1.0;
  double* out_rows[8];
  const int distinct[8] = {3, 6, 0, 5, 1, 7, 2, 4};
  for (int l = 0; l < 8; ++l) out_rows[l] = out[distinct[l]];
  firn::store_rows_of_6(out_rows, a, b);
  for (int l = 0; l < 8; ++l) {
    for (int c = 0; c < 6; ++c) CHECK(out[distinct[l]][c] == data[order[l]][c]);
    CHECK(out[distinct[l]][6] == -1.0);  // the double after each row is untouched
  }
}
