#include "confmap/core/npy.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "confmap/core/error.h"

namespace confmap {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / (name + std::to_string(::getpid()) + ".npy")).string();
}

TEST(Npy, RoundTripKeepsShapeAndValues) {
  const std::string path = TempPath("confmap_npy_");
  for (const std::vector<int64_t>& shape : {std::vector<int64_t>{1, 2, 3, 4}, {5}, {}}) {
    NpyArray a;
    a.shape = shape;
    for (int64_t i = 0; i < a.Size(); ++i) a.data.push_back(0.5f * static_cast<float>(i) - 3.25f);
    WriteNpy(path, a);
    const NpyArray b = ReadNpy(path);
    EXPECT_EQ(b.shape, a.shape);
    EXPECT_EQ(b.data, a.data);
  }
  // Byte for byte the header numpy.save writes (format 1.0, shape as Python prints a tuple).
  NpyArray a;
  a.shape = {1, 2, 3};
  a.data.assign(6, 1.0f);
  WriteNpy(path, a);
  std::ifstream in(path, std::ios::binary);
  std::string head(128, '\0');
  in.read(head.data(), 128);
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 2, 3), }";
  EXPECT_EQ(head.substr(0, 10), std::string("\x93NUMPY\x01\x00\x76\x00", 10));
  EXPECT_EQ(head.substr(10, dict.size()), dict);
  EXPECT_EQ(head[127], '\n');
  std::filesystem::remove(path);
}

// A version-1 .npy file with `dict` as its header (padded to 128 bytes) and `payload` zero bytes.
void WriteNpy1(const std::string& path, std::string dict, std::size_t payload) {
  dict.append(128 - 10 - dict.size() - 1, ' ');
  dict += '\n';
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const char len[2] = {static_cast<char>(dict.size()), 0};
  out.write(len, 2);
  out << dict << std::string(payload, '\0');
}

TEST(Npy, AShapeAskingForMoreThanTheFileHoldsIsRefusedBeforeAllocating) {
  const std::string path = TempPath("confmap_npy_huge_");
  for (const char* shape : {"(1073741824,)", "(4294967296, 4294967296, 4294967296)"}) {
    WriteNpy1(path, std::string("{'descr': '<f4', 'fortran_order': False, 'shape': ") + shape + ", }", 8);
    try {
      ReadNpy(path);
      ADD_FAILURE() << shape << " believed";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()),
                path + ": the shape " + shape + " asks for more float32 values than the 2 the file holds");
    }
  }
  std::filesystem::remove(path);
}

TEST(Npy, RejectsOtherDtypesNamingTheFile) {
  const std::string path = TempPath("confmap_npy_f8_");
  WriteNpy1(path, "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", 16);
  try {
    ReadNpy(path);
    ADD_FAILURE() << "float64 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'<f8'"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace confmap
