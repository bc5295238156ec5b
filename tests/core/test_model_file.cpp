#include <catch2/catch.hpp>
#include <fstream>
#include <iterator>

#include "facetrack/core/error.hpp"
#include "facetrack/core/input_file.hpp"
#include "facetrack/core/model_file.hpp"
#include "facetrack/core/output_file.hpp"
#include "test_data.hpp"

using namespace facetrack;
using facetrack::testing::TempDir;

namespace {

std::vector<char> slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void spit(const std::filesystem::path& p, const std::vector<char>& bytes) {
  std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

ModelFile sample_file() {
  ModelFile file;
  ByteWriter a;
  a.u32(42);
  a.f64(3.25);
  a.string("hello");
  a.matrix_f64(Eigen::MatrixXd::Identity(3, 2));
  a.matrix_f32(Eigen::MatrixXf::Constant(2, 2, 1.5f));
  a.vector_i32({1, -2, 3});
  file.add(make_tag("AAAA"), 1, a);
  ByteWriter b;
  b.i32(-7);
  file.add(make_tag("BBBB"), 3, b);
  return file;
}

}  // namespace

TEST_CASE("model file round trip") {
  TempDir dir;
  sample_file().save(dir / "m.ftm");
  const ModelFile file = ModelFile::load(dir / "m.ftm");
  REQUIRE(file.sections().size() == 2);
  ByteReader a = file.reader(make_tag("AAAA"), 1);
  CHECK(a.u32() == 42);
  CHECK(a.f64() == 3.25);
  CHECK(a.string() == "hello");
  CHECK(a.matrix_f64() == Eigen::MatrixXd::Identity(3, 2));
  CHECK(a.matrix_f32() == Eigen::MatrixXf::Constant(2, 2, 1.5f));
  CHECK(a.vector_i32() == std::vector<int>{1, -2, 3});
  a.expect_end();
  ByteReader b = file.reader(make_tag("BBBB"), 3);
  CHECK(b.i32() == -7);
  CHECK_FALSE(file.has(make_tag("CCCC")));
  CHECK_THROWS_WITH(file.section(make_tag("CCCC")), Catch::Contains("no CCCC section"));
}

TEST_CASE("the file starts with the magic and is little-endian") {
  TempDir dir;
  sample_file().save(dir / "m.ftm");
  const auto bytes = slurp(dir / "m.ftm");
  REQUIRE(bytes.size() > 16);
  CHECK(std::string(bytes.begin(), bytes.begin() + 7) == "FTMODEL");
  CHECK(bytes[8] == 1);  // format version 1, least significant byte first
  CHECK(bytes[9] == 0);
}

TEST_CASE("truncated, corrupt, foreign and newer files are refused") {
  TempDir dir;
  sample_file().save(dir / "m.ftm");
  const auto good = slurp(dir / "m.ftm");

  SECTION("truncated at every length") {
    for (std::size_t n = 0; n < good.size(); n += 7) {
      spit(dir / "t.ftm", std::vector<char>(good.begin(), good.begin() + static_cast<long>(n)));
      CHECK_THROWS_AS(ModelFile::load(dir / "t.ftm"), Error);
    }
    spit(dir / "t.ftm", std::vector<char>(good.begin(), good.end() - 1));
    CHECK_THROWS_WITH(ModelFile::load(dir / "t.ftm"), Catch::Contains("t.ftm"));
  }
  SECTION("a flipped byte anywhere after the header") {
    for (std::size_t i = 16; i < good.size(); ++i) {
      auto bad = good;
      bad[i] ^= 0x10;
      spit(dir / "f.ftm", bad);
      CHECK_THROWS_AS(ModelFile::load(dir / "f.ftm"), Error);
    }
    auto bad = good;
    bad[40] ^= 0x01;
    spit(dir / "f.ftm", bad);
    CHECK_THROWS_WITH(ModelFile::load(dir / "f.ftm"), Catch::Contains("corrupt") || Catch::Contains("truncated"));
  }
  SECTION("not a model") {
    std::ofstream(dir / "x.ftm") << "version: 1\nn_points: 68\n";
    CHECK_THROWS_WITH(ModelFile::load(dir / "x.ftm"), Catch::Contains("not a facetrack model"));
  }
  SECTION("newer format") {
    auto newer = good;
    newer[8] = 9;
    spit(dir / "n.ftm", newer);
    CHECK_THROWS_WITH(ModelFile::load(dir / "n.ftm"), Catch::Contains("newer facetrack"));
  }
  SECTION("newer section") {
    const ModelFile file = ModelFile::load(dir / "m.ftm");
    CHECK_THROWS_WITH(file.reader(make_tag("BBBB"), 2), Catch::Contains("newer facetrack"));
  }
  SECTION("missing file") {
    CHECK_THROWS_WITH(ModelFile::load(dir / "none.ftm"), Catch::Contains("cannot open"));
  }
}

TEST_CASE("ByteReader refuses reads past the end and leftovers") {
  ByteWriter w;
  w.u32(5);
  const auto bytes = w.bytes();
  ByteReader r(bytes, "ctx");
  CHECK_THROWS_WITH(r.u64(), Catch::Contains("ctx") && Catch::Contains("truncated"));
  ByteReader r2(bytes, "ctx");
  CHECK_THROWS_WITH(r2.string(), Catch::Contains("truncated"));  // claims 5 bytes, has 0
  ByteReader r3(bytes, "ctx");
  r3.i32();
  r3.expect_end();
  ByteWriter w2;
  w2.u64(1);
  const auto more = w2.bytes();
  ByteReader r4(more, "ctx");
  r4.u32();
  CHECK_THROWS_WITH(r4.expect_end(), Catch::Contains("unexpected bytes"));
}

// Issue 20: a section tag was printed raw, so a NUL in it cut the message short.
TEST_CASE("a corrupt section tag is printed escaped, the whole message after it kept") {
  TempDir dir;
  std::string bytes(ModelFile::kMagic.begin(), ModelFile::kMagic.end());
  bytes += std::string("\x01\0\0\0\x01\0\0\0", 8);           // format version 1, one section
  bytes += std::string("\xb0\v\x12\0", 4);                   // the tag
  bytes += std::string("\x01\0\0\0\x09\0\0\0\0\0\0\0", 12);  // version 1, 9 bytes claimed
  bytes += std::string(4, '\0');                             // the CRC
  std::ofstream(dir / "tag.ftm", std::ios::binary) << bytes;
  CHECK_THROWS_WITH(
      ModelFile::load(dir / "tag.ftm"),
      Catch::EndsWith("tag.ftm: truncated model file (section \\xb0\\x0b\\x12\\x00 claims 9 bytes, 0 remain)"));
}

// Found by fuzz_face_model on the shipped model (TXRF's texture frame has no modes): reading an
// empty matrix passed a null pointer to memcpy, which the sanitizer build (test.sh --sanitize)
// stops on.
TEST_CASE("ByteReader reads empty matrices and vectors back") {
  ByteWriter w;
  w.matrix_f64(Eigen::MatrixXd(0, 3));
  w.matrix_f32(Eigen::MatrixXf(0, 0));
  w.vector_i32({});
  w.string("");
  const auto bytes = w.bytes();
  ByteReader r(bytes, "ctx");
  CHECK(r.matrix_f64().cols() == 3);
  CHECK(r.matrix_f32().size() == 0);
  CHECK(r.vector_i32().empty());
  CHECK(r.string().empty());
  r.expect_end();
}

// A matrix whose two u32 sizes multiply past 2^64 (in bytes) is truncated, not a huge allocation.
TEST_CASE("ByteReader refuses a matrix whose size overflows") {
  ByteWriter w;
  w.u32(1u << 31);
  w.u32(1u << 31);
  w.f64(1.0);
  const auto bytes = w.bytes();
  ByteReader f64(bytes, "ctx");
  CHECK_THROWS_WITH(f64.matrix_f64(), Catch::Contains("ctx: truncated (a matrix exceeds the section)"));
  ByteReader f32(bytes, "ctx");
  CHECK_THROWS_WITH(f32.matrix_f32(), Catch::Contains("ctx: truncated (a matrix exceeds the section)"));
  // Found by fuzz_animation_prior: a 0 x 4e9 matrix has no elements, but checking it took minutes.
  ByteWriter empty;
  empty.u32(0);
  empty.u32(0xffffffffu);
  const auto empty_bytes = empty.bytes();
  ByteReader wide(empty_bytes, "ctx");
  CHECK_THROWS_WITH(wide.matrix_f64(), Catch::Contains("ctx: truncated (a matrix exceeds the section)"));
}

TEST_CASE("saving over an existing file replaces it atomically") {
  TempDir dir;
  std::ofstream(dir / "m.ftm") << "old";
  sample_file().save(dir / "m.ftm");
  CHECK_NOTHROW(ModelFile::load(dir / "m.ftm"));
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) entries += e.is_regular_file();
  CHECK(entries == 1);  // no temporary left behind
  CHECK_THROWS_AS(sample_file().save(dir / "missing-folder" / "m.ftm"), Error);
}

TEST_CASE("a folder, a device or a pipe is refused as a model file, at once") {
  TempDir dir;
  CHECK_THROWS_WITH(ModelFile::load(dir.path()), Catch::Contains("is a folder"));
  CHECK_THROWS_WITH(ModelFile::load(dir / "none.ftm"), Catch::Contains("none.ftm: cannot open model file"));
  // /dev/zero never ends: reading it whole would hang.
  if (std::filesystem::exists("/dev/zero")) {
    CHECK_THROWS_WITH(ModelFile::load("/dev/zero"), Catch::Contains("not a regular file"));
    // The text readers (CSVs, lists, .pts) check the same before they read.
    CHECK_THROWS_WITH(require_regular_file("/dev/zero", "results CSV"),
                      Catch::Contains("/dev/zero: results CSV is not a regular file"));
  }
  CHECK_THROWS_WITH(require_regular_file(dir.path(), "list file"), Catch::Contains("list file is a folder"));
}

TEST_CASE("writing through a symbolic link replaces its target and keeps the link") {
  TempDir dir;
  std::ofstream(dir / "target.ftm") << "old";
  std::filesystem::create_symlink(dir / "target.ftm", dir / "link.ftm");
  sample_file().save(dir / "link.ftm");
  CHECK(std::filesystem::is_symlink(dir / "link.ftm"));
  CHECK_NOTHROW(ModelFile::load(dir / "target.ftm"));
  CHECK(output_file(dir / "link.ftm") == std::filesystem::weakly_canonical(dir / "target.ftm"));
  CHECK(output_file(dir / "plain.ftm") == dir / "plain.ftm");
  // A folder, or a file in a folder that does not exist.
  CHECK_THROWS_WITH(output_file(dir.path()), Catch::Contains("it is a folder"));
  CHECK_THROWS_WITH(output_file(dir / "no" / "x.ftm"), Catch::Contains("folder does not exist"));
}
