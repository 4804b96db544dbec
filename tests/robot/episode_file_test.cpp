// ACT-layout HDF5 episodes: our writer -> our reader, the layout as HDF5 itself sees it,
// h5py's files (the PyTorch reference's synthetic.py, an ACT-style float32 file) and h5py
// reading ours, a file left by a process that died after a flush, and rejections.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "camera/camera.h"
#include "record/episode_file.h"
#include "tiny_policy.h"

namespace omni::robot {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) { return testing::scratch_dir(name); }

// Frame t of a camera: every pixel's B, G, R are distinct functions of (t, y, x, camera).
cv::Mat test_frame(int camera, int t, int height, int width) {
  cv::Mat bgr(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>((t * 7 + y * 3 + x + camera * 50) % 256),
                                          static_cast<uchar>((t + y + 2 * x + 1) % 256),
                                          static_cast<uchar>((255 - t - x * y) % 256));
    }
  }
  return bgr;
}

double qpos_value(int t, int d) { return 0.25 * t - 0.01 * d + 1e-9 * t * d; }
double action_value(int t, int d) { return -0.5 * t + 0.125 * d; }

// Writes `length` steps of two cameras (cam_wrist 5x4, cam_high 8x6) and dim 13.
void write_test_episode(const std::string& path, int length, bool close = true) {
  EpisodeWriter writer(path, {{"cam_wrist", 4, 5}, {"cam_high", 6, 8}}, 13, true, "pick");
  std::vector<double> qpos(13), action(13);
  for (int t = 0; t < length; ++t) {
    const std::vector<cv::Mat> frames{test_frame(0, t, 4, 5), test_frame(1, t, 6, 8)};
    for (int d = 0; d < 13; ++d) {
      qpos[d] = qpos_value(t, d);
      action[d] = action_value(t, d);
    }
    writer.append(frames, qpos, action);
  }
  EXPECT_EQ(writer.length(), static_cast<std::size_t>(length));
  if (close) writer.close();
}

bool python_has_h5py() { return std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") == 0; }

// The PyTorch reference (converters/torch).
fs::path torch_reference_dir() { return testing::source_root() / "converters" / "torch"; }

int run_python(const std::string& script, const fs::path& dir) {
  const fs::path file = dir / "script.py";
  std::ofstream(file) << script;
  return std::system(("/usr/bin/python3 " + file.string()).c_str());
}

TEST(EpisodeFile, RoundTripKeepsEveryValue) {
  const fs::path path = temp_dir("round_trip") / "episode_0.hdf5";
  write_test_episode(path.string(), 5);

  EpisodeReader reader(path.string());
  EXPECT_EQ(reader.length(), 5u);
  EXPECT_EQ(reader.qpos_dim(), 13u);
  EXPECT_EQ(reader.action_dim(), 13u);
  EXPECT_TRUE(reader.sim());
  EXPECT_EQ(reader.task(), "pick");
  ASSERT_EQ(reader.cameras().size(), 2u);
  // HDF5 lists the datasets by name.
  EXPECT_EQ(reader.cameras()[0].name, "cam_high");
  EXPECT_EQ(reader.cameras()[0].height, 6);
  EXPECT_EQ(reader.cameras()[0].width, 8);
  EXPECT_EQ(reader.cameras()[1].name, "cam_wrist");
  EXPECT_EQ(reader.camera_index("cam_wrist"), 1u);
  EXPECT_THROW(reader.camera_index("cam_chest"), Error);

  cv::Mat rgb, bgr;
  for (int t = 0; t < 5; ++t) {
    for (int c = 0; c < 2; ++c) {
      const int camera = c == 0 ? 1 : 0;  // file order: cam_high (written second), cam_wrist
      const cv::Mat expected = test_frame(camera, t, c == 0 ? 6 : 4, c == 0 ? 8 : 5);
      reader.read_bgr(c, t, bgr);
      ASSERT_EQ(bgr.size(), expected.size());
      EXPECT_EQ(cv::norm(bgr, expected, cv::NORM_INF), 0) << "camera " << c << " frame " << t;
      reader.read_rgb(c, t, rgb);
      // Stored as RGB: channel 0 of the file is the frame's red.
      EXPECT_EQ(rgb.at<cv::Vec3b>(1, 2)[0], expected.at<cv::Vec3b>(1, 2)[2]);
      EXPECT_EQ(rgb.at<cv::Vec3b>(1, 2)[2], expected.at<cv::Vec3b>(1, 2)[0]);
    }
    std::vector<double> qpos(13), action(13);
    reader.read_qpos(t, qpos);
    reader.read_action(t, action);
    for (int d = 0; d < 13; ++d) {
      EXPECT_EQ(qpos[d], qpos_value(t, d));
      EXPECT_EQ(action[d], action_value(t, d));
    }
  }
  std::vector<double> row(13);
  EXPECT_THROW(reader.read_qpos(5, row), Error);
  EXPECT_THROW(reader.read_rgb(2, 0, rgb), Error);
  std::vector<double> short_row(12);
  EXPECT_THROW(reader.read_action(0, short_row), Error);
}

TEST(EpisodeFile, DatasetsAreChunkedAndExtendible) {
  const fs::path path = temp_dir("extendible") / "episode.hdf5";
  write_test_episode(path.string(), 70);  // more rows than one qpos chunk (64)

  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  for (const char* name : {"/observations/images/cam_high", "/observations/qpos", "/action"}) {
    const hid_t dataset = H5Dopen2(file, name, H5P_DEFAULT);
    ASSERT_GE(dataset, 0) << name;
    const hid_t properties = H5Dget_create_plist(dataset);
    EXPECT_EQ(H5Pget_layout(properties), H5D_CHUNKED) << name;
    const hid_t space = H5Dget_space(dataset);
    hsize_t dims[4] = {}, max_dims[4] = {};
    H5Sget_simple_extent_dims(space, dims, max_dims);
    EXPECT_EQ(dims[0], 70u) << name;
    EXPECT_EQ(max_dims[0], H5S_UNLIMITED) << name;
    const hid_t type = H5Dget_type(dataset);
    if (std::string(name).find("images") != std::string::npos) {
      EXPECT_TRUE(H5Tequal(type, H5T_STD_U8LE) > 0);
      EXPECT_EQ(dims[1], 6u);
      EXPECT_EQ(dims[2], 8u);
      EXPECT_EQ(dims[3], 3u);
    } else {
      EXPECT_TRUE(H5Tequal(type, H5T_IEEE_F64LE) > 0) << name;
      EXPECT_EQ(dims[1], 13u);
    }
    H5Tclose(type);
    H5Sclose(space);
    H5Pclose(properties);
    H5Dclose(dataset);
  }
  H5Fclose(file);

  EpisodeReader reader(path.string());
  std::vector<double> qpos(13);
  reader.read_qpos(69, qpos);
  EXPECT_EQ(qpos[3], qpos_value(69, 3));
  cv::Mat bgr;
  reader.read_bgr(0, 66, bgr);
  EXPECT_EQ(cv::norm(bgr, test_frame(1, 66, 6, 8), cv::NORM_INF), 0);
}

TEST(EpisodeFile, AFlushedEpisodeSurvivesAProcessThatDies) {
  const fs::path path = temp_dir("died") / "episode.hdf5";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    EpisodeWriter writer(path.string(), {{"cam_high", 6, 8}}, 13, true);
    std::vector<double> qpos(13, 0.5), action(13, 0.25);
    for (int t = 0; t < 3; ++t) writer.append(std::vector<cv::Mat>{test_frame(1, t, 6, 8)}, qpos, action);
    writer.flush();
    ::_exit(0);  // no close, no destructors: what a crash after the last flush leaves
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  // Never closed: it keeps its temporary name (no partial file carries the final one).
  EXPECT_FALSE(fs::exists(path));
  EpisodeReader reader(path.string() + ".tmp");
  EXPECT_EQ(reader.length(), 3u);
  cv::Mat bgr;
  reader.read_bgr(0, 2, bgr);
  EXPECT_EQ(cv::norm(bgr, test_frame(1, 2, 6, 8), cv::NORM_INF), 0);
}

// Expects the reader to throw omni::Error whose message contains `needle`.
void expect_rejected(const fs::path& path, const std::string& needle) {
  try {
    EpisodeReader reader(path.string());
    ADD_FAILURE() << path << " was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(EpisodeFile, RejectsFilesThatAreNotEpisodes) {
  const fs::path dir = temp_dir("reject");
  expect_rejected(dir / "missing.hdf5", "no such episode file");

  std::ofstream(dir / "text.hdf5") << "these are not the bytes of an HDF5 file\n";
  expect_rejected(dir / "text.hdf5", "not an HDF5 file");

  // A valid episode cut in half.
  write_test_episode((dir / "whole.hdf5").string(), 20);
  fs::copy_file(dir / "whole.hdf5", dir / "truncated.hdf5");
  fs::resize_file(dir / "truncated.hdf5", fs::file_size(dir / "whole.hdf5") / 2);
  expect_rejected(dir / "truncated.hdf5", "truncated");

  // HDF5 signature, then garbage.
  {
    std::ofstream garbage(dir / "garbage.hdf5", std::ios::binary);
    garbage << "\x89HDF\r\n\x1a\n";
    for (int i = 0; i < 4096; ++i) garbage.put(static_cast<char>((i * 131 + 7) % 256));
  }
  EXPECT_THROW(EpisodeReader((dir / "garbage.hdf5").string()), Error);

  // HDF5 files of another layout, written with the C API.
  auto make_file = [&](const std::string& name, auto&& fill) {
    const fs::path path = dir / name;
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    fill(file);
    H5Fclose(file);
    return path;
  };
  auto dataset = [](hid_t where, const char* name, hid_t type, std::vector<hsize_t> dims) {
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t id = H5Dcreate2(where, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(id);
    H5Sclose(space);
  };
  auto groups = [](hid_t file) {
    H5Gclose(H5Gcreate2(file, "observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    H5Gclose(H5Gcreate2(file, "observations/images", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  };
  expect_rejected(make_file("other.hdf5", [&](hid_t f) { dataset(f, "weights", H5T_IEEE_F32LE, {4, 4}); }),
                  "not an ACT episode");
  expect_rejected(make_file("no_cameras.hdf5",
                            [&](hid_t f) {
                              groups(f);
                              dataset(f, "observations/qpos", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "action", H5T_IEEE_F32LE, {3, 13});
                            }),
                  "no camera");
  expect_rejected(make_file("float_images.hdf5",
                            [&](hid_t f) {
                              groups(f);
                              dataset(f, "observations/qpos", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "action", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "observations/images/cam_high", H5T_IEEE_F32LE, {3, 4, 5, 3});
                            }),
                  "is not uint8");
  expect_rejected(make_file("gray_images.hdf5",
                            [&](hid_t f) {
                              groups(f);
                              dataset(f, "observations/qpos", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "action", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "observations/images/cam_high", H5T_STD_U8LE, {3, 4, 5, 1});
                            }),
                  "expected [T, H, W, 3]");
  expect_rejected(make_file("short_action.hdf5",
                            [&](hid_t f) {
                              groups(f);
                              dataset(f, "observations/qpos", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "action", H5T_IEEE_F32LE, {2, 13});
                              dataset(f, "observations/images/cam_high", H5T_STD_U8LE, {3, 4, 5, 3});
                            }),
                  "/action has 2 rows");
  expect_rejected(make_file("short_camera.hdf5",
                            [&](hid_t f) {
                              groups(f);
                              dataset(f, "observations/qpos", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "action", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "observations/images/cam_high", H5T_STD_U8LE, {2, 4, 5, 3});
                            }),
                  "has 2 frames");
  expect_rejected(make_file("int_qpos.hdf5",
                            [&](hid_t f) {
                              groups(f);
                              dataset(f, "observations/qpos", H5T_STD_I32LE, {3, 13});
                              dataset(f, "action", H5T_IEEE_F32LE, {3, 13});
                              dataset(f, "observations/images/cam_high", H5T_STD_U8LE, {3, 4, 5, 3});
                            }),
                  "/observations/qpos is not float");
  expect_rejected(make_file("qpos_group.hdf5",
                            [&](hid_t f) {
                              groups(f);
                              H5Gclose(H5Gcreate2(f, "observations/qpos", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
                            }),
                  "is not a dataset");
}

// A written episode's bytes, and copies of them with some bytes changed (for the checks that
// run before HDF5 decodes a structure).
struct EpisodeBytes {
  fs::path dir;
  std::string bytes;

  explicit EpisodeBytes(const fs::path& folder) : dir(folder) {
    write_test_episode((dir / "whole.hdf5").string(), 2);
    std::ifstream in(dir / "whole.hdf5", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // A copy named `name` with `count` bytes from `offset` set to `value`.
  fs::path changed(const std::string& name, std::size_t offset, char value, std::size_t count = 1) const {
    std::string copy = bytes;
    std::fill_n(copy.begin() + static_cast<std::ptrdiff_t>(offset), count, value);
    std::ofstream(dir / name, std::ios::binary) << copy;
    return dir / name;
  }
};

// The task string's characters live in a global heap collection; Debian's HDF5 1.10.8 loops
// forever on a free-space object of size 0 there and copies past its buffer when an object is
// longer than the string. Each corruption is refused before HDF5 loads the collection.
TEST(EpisodeFile, RefusesACorruptGlobalHeapBeforeHdf5ReadsIt) {
  const EpisodeBytes episode(temp_dir("global_heap"));
  const std::string& bytes = episode.bytes;
  const std::size_t heap = bytes.find(std::string("GCOL\x01", 5));
  ASSERT_NE(heap, std::string::npos);
  // Collection header 16 bytes; object 1 ("pick": header 16 bytes, data padded to 8) at +16,
  // then the free space (index 0) at +40, its size field 8 bytes into its header.
  ASSERT_EQ(bytes[heap + 16], 1);
  ASSERT_EQ(bytes[heap + 24], 4);
  ASSERT_EQ(bytes.substr(heap + 32, 4), "pick");
  ASSERT_EQ(bytes[heap + 40], 0);
  expect_rejected(episode.changed("empty_free_space.hdf5", heap + 48, 0, 8),
                  "attribute task: a global heap object's size 0 is corrupt");
  expect_rejected(episode.changed("longer_object.hdf5", heap + 24, 5),
                  "the string's length 4 is not its global heap object's size 5");
  expect_rejected(episode.changed("other_index.hdf5", heap + 16, 2), "the global heap has no object 1");
  expect_rejected(episode.changed("bad_signature.hdf5", heap, 'X'), "no global heap collection");
  expect_rejected(episode.changed("huge_collection.hdf5", heap + 15, 1), "does not fit the file");
  // The untouched file still reads.
  EXPECT_EQ(EpisodeReader((episode.dir / "whole.hdf5").string()).task(), "pick");
}

// The root group's object header, walked before HDF5 decodes it: HDF5 1.10.8 overflowed the
// heap copying an enum larger than its base type (H5Aget_type on sim), trusts that names end
// inside their message, and crashed on an attribute whose dataspace overruns it (H5Aexists).
// The sim attribute is an enum bool (1 byte over int8).
TEST(EpisodeFile, RefusesAMalformedObjectHeaderBeforeHdf5DecodesIt) {
  const EpisodeBytes episode(temp_dir("object_header"));
  const std::string& bytes = episode.bytes;
  // A version 1 attribute message: 8-byte message header (type 0x000c), then version 1,
  // reserved, name size 4, datatype size, dataspace size, "sim\0" padded to 8, the datatype.
  const std::size_t name = bytes.find(std::string("sim\0\0\0\0\0", 8));
  ASSERT_NE(name, std::string::npos);
  const std::size_t message = name - 16, datatype = name + 8;
  ASSERT_EQ(bytes[message], 0x0c);
  ASSERT_EQ(bytes[message + 8], 1);
  ASSERT_EQ(bytes[name - 6], 4);
  ASSERT_EQ(bytes[datatype], 0x18);  // enum, datatype version 1
  ASSERT_EQ(bytes[datatype + 4], 1);
  expect_rejected(episode.changed("wide_enum.hdf5", datatype + 4, 5),
                  "the root group: an enum of 5 bytes over a base type of 1 bytes: malformed");
  expect_rejected(episode.changed("unterminated_name.hdf5", name - 6, 3),
                  "an attribute's name is not a NUL-terminated string");
  expect_rejected(episode.changed("unknown_class.hdf5", datatype, 0x1d), "datatype class 13 is not HDF5's");
  // The datatype's and the dataspace's sizes (2 bytes each, before the name) bound them: HDF5
  // decodes each from where the sizes place it, and copies the data by the dataspace's points.
  const std::size_t datatype_size = static_cast<unsigned char>(bytes[name - 4]);
  ASSERT_EQ(bytes[name - 3], 0);
  const std::size_t dataspace = datatype + ((datatype_size + 7) & ~std::size_t{7});
  ASSERT_EQ(bytes[dataspace], 1);      // version 1
  ASSERT_EQ(bytes[dataspace + 1], 0);  // scalar: rank 0
  expect_rejected(episode.changed("short_datatype.hdf5", name - 4, 8), "the root group: a datatype overruns its message");
  expect_rejected(episode.changed("long_datatype.hdf5", name - 3, 1),
                  "the root group: an attribute's datatype and dataspace overrun its message");
  expect_rejected(episode.changed("dataspace_version.hdf5", dataspace, 3), "the root group: dataspace message version 3");
  expect_rejected(episode.changed("dataspace_rank.hdf5", dataspace + 1, 1),
                  "the root group: a dataspace overruns its message");
  EXPECT_TRUE(EpisodeReader((episode.dir / "whole.hdf5").string()).sim());
}

// Little-endian bytes of `values`, `width` bytes each, as HDF5 stores integers.
std::string little_endian_bytes(std::initializer_list<std::uint64_t> values, int width) {
  std::string bytes;
  for (std::uint64_t value : values) {
    for (int i = 0; i < width; ++i) bytes.push_back(static_cast<char>((value >> (8 * i)) & 0xff));
  }
  return bytes;
}

// A dataset's storage, checked through HDF5's own view of it before H5Dread: HDF5 1.10.8
// overflowed the heap reading a frame whose chunk dimensions are larger than the chunk stored.
TEST(EpisodeFile, RefusesChunksThatDisagreeWithTheirShapeBeforeHdf5ReadsThem) {
  const EpisodeBytes episode(temp_dir("chunk_layout"));
  const std::string& bytes = episode.bytes;
  // cam_wrist (4x5) is stored one frame per chunk: a version 3 layout message holds version,
  // class 2 (chunked), rank + 1, the chunk index's address, then the chunk's dimensions and
  // the element size, 4 bytes each.
  const std::size_t dims = bytes.find(little_endian_bytes({1, 4, 5, 3, 1}, 4));
  ASSERT_NE(dims, std::string::npos);
  ASSERT_EQ(bytes[dims - 11], 3);
  ASSERT_EQ(bytes[dims - 10], 2);
  ASSERT_EQ(bytes[dims - 9], 5);
  expect_rejected(episode.changed("wider_chunk.hdf5", dims + 8, 6),
                  "/observations/images/cam_wrist: chunk dimension 2 is 6, larger than the dataset's fixed 5");
  // Half as high: each stored chunk (60 bytes) is twice what the dimensions say.
  expect_rejected(episode.changed("lower_chunk.hdf5", dims + 4, 2),
                  "/observations/images/cam_wrist: a chunk of 60 bytes where its shape needs 30");
  expect_rejected(episode.changed("empty_chunk.hdf5", dims + 4, 0), "cam_wrist");
  EXPECT_EQ(EpisodeReader((episode.dir / "whole.hdf5").string()).length(), 2u);
}

// A group's local heap (its member names), walked before HDF5 loads it: HDF5 1.10.8 follows
// its free list without bound, so a free block that names itself as the next loops forever
// (in H5Lexists, and in H5Oget_info_by_name for all fields). Each of the 3 groups' heaps.
TEST(EpisodeFile, RefusesALocalHeapWhoseFreeListIsACycle) {
  const EpisodeBytes episode(temp_dir("local_heap"));
  const std::string& bytes = episode.bytes;
  auto field = [&](std::size_t at) {  // 8-byte little-endian lengths and addresses here
    std::uint64_t value = 0;
    for (int i = 7; i >= 0; --i) value = (value << 8) | static_cast<unsigned char>(bytes[at + i]);
    return value;
  };
  int heaps = 0;
  for (std::size_t heap = bytes.find("HEAP"); heap != std::string::npos; heap = bytes.find("HEAP", heap + 4)) {
    // "HEAP", version 0, 3 reserved, the data size, the first free block's offset, the data's address.
    ASSERT_EQ(bytes[heap + 4], 0);
    const std::uint64_t free_block = field(heap + 16), data = field(heap + 24);
    ASSERT_NE(free_block, 1u) << "the test needs a heap with free space";
    ASSERT_EQ(field(data + free_block), 1u);  // the last free block: no next
    std::string copy = bytes;
    copy.replace(data + free_block, 8, little_endian_bytes({free_block}, 8));
    const fs::path path = episode.dir / ("cycle_" + std::to_string(heaps++) + ".hdf5");
    std::ofstream(path, std::ios::binary) << copy;
    expect_rejected(path, "a local heap's free list is corrupt");
  }
  EXPECT_EQ(heaps, 3);
}

// The v1 B-trees (a group's members, a dataset's chunks), walked before HDF5 follows them:
// HDF5 1.10.8 recurses without end through a node that names itself as its child. Each node
// of the file is raised to level 1 with every child pointing back at it.
TEST(EpisodeFile, RefusesABtreeNodeThatIsItsOwnChild) {
  const EpisodeBytes episode(temp_dir("btree"));
  const std::string& bytes = episode.bytes;
  auto field = [&](std::size_t at, int width) {
    std::uint64_t value = 0;
    for (int i = width - 1; i >= 0; --i) value = (value << 8) | static_cast<unsigned char>(bytes[at + i]);
    return value;
  };
  int trees[2] = {0, 0};
  for (std::size_t node = bytes.find("TREE"); node != std::string::npos; node = bytes.find("TREE", node + 4)) {
    // "TREE", type, level, entries (2), 2 siblings (8 each), then keys and children alternating.
    const int type = bytes[node + 4];
    ASSERT_TRUE(type == 0 || type == 1);
    ASSERT_EQ(bytes[node + 5], 0);
    const std::size_t entries = field(node + 6, 2);
    // A group's key is a heap offset (8); a chunk's: its size (4, the first field), a filter
    // mask (4) and an offset (8) per dimension and one more: 32 for qpos and action, 48 for frames.
    const std::size_t key = type == 0 ? 8 : field(node + 24, 4) == 6656 ? 32 : 48;
    std::string copy = bytes;
    copy[node + 5] = 1;
    for (std::size_t e = 0; e < entries; ++e) {
      copy.replace(node + 24 + (e + 1) * key + e * 8, 8, little_endian_bytes({node}, 8));
    }
    const fs::path path = episode.dir / ("cycle_" + std::to_string(node) + ".hdf5");
    std::ofstream(path, std::ios::binary) << copy;
    expect_rejected(path, "a B-tree node at level 1 where its parent needs level 0");
    ++trees[type];
  }
  EXPECT_EQ(trees[0], 3);  // the root, /observations, /observations/images
  EXPECT_EQ(trees[1], 4);  // qpos, action, 2 cameras
}

// Links and attributes in dense storage (a fractal heap, which the checks do not walk) are
// refused: HDF5 writes them so with the latest format and many members (h5py's
// libver="latest"); an episode's few members are kept compact.
TEST(EpisodeFile, RefusesLinksAndAttributesInDenseStorage) {
  const fs::path dir = temp_dir("dense");
  auto make = [&](const std::string& name, bool dense_links) {
    const fs::path path = dir / name;
    const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
    const hid_t group_properties = H5Pcreate(H5P_GROUP_CREATE);
    if (dense_links) H5Pset_link_phase_change(group_properties, 0, 0);
    const hid_t group = H5Gcreate2(file, "observations", H5P_DEFAULT, group_properties, H5P_DEFAULT);
    H5Gclose(H5Gcreate2(group, "images", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    if (!dense_links) {
      const hid_t object_properties = H5Pcreate(H5P_DATASET_CREATE);
      H5Pset_attr_phase_change(object_properties, 0, 0);
      const hid_t space = H5Screate(H5S_SCALAR);
      const hid_t dataset =
          H5Dcreate2(group, "qpos", H5T_IEEE_F32LE, space, H5P_DEFAULT, object_properties, H5P_DEFAULT);
      const int value = 1;
      const hid_t attribute = H5Acreate2(dataset, "note", H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(attribute, H5T_NATIVE_INT, &value);
      H5Aclose(attribute);
      H5Dclose(dataset);
      H5Sclose(space);
      H5Pclose(object_properties);
    }
    H5Gclose(group);
    H5Pclose(group_properties);
    H5Fclose(file);
    H5Pclose(access);
    return path;
  };
  expect_rejected(make("dense_links.hdf5", true),
                  "/observations: links in dense storage (a fractal heap): not supported");
  expect_rejected(make("dense_attributes.hdf5", false),
                  "/observations/qpos: attributes in dense storage (a fractal heap): not supported");
}

// An episode of 3 steps written with the C API, cam_high's storage set by `camera` (dataset
// creation properties) and its pixels 0, 1, 2, ... (mod 256).
fs::path write_with_camera_storage(const fs::path& path, hid_t camera) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(H5Gcreate2(file, "observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Gclose(H5Gcreate2(file, "observations/images", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  auto dataset = [&](const char* name, hid_t type, std::vector<hsize_t> dims, hid_t properties, hid_t memory,
                     const void* data) {
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t id = H5Dcreate2(file, name, type, space, H5P_DEFAULT, properties, H5P_DEFAULT);
    EXPECT_GE(H5Dwrite(id, memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0) << name;
    H5Dclose(id);
    H5Sclose(space);
  };
  const std::vector<float> rows(3 * 13, 0.5f);
  std::vector<unsigned char> pixels(3 * 4 * 5 * 3);
  for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<unsigned char>(i % 256);
  dataset("observations/qpos", H5T_IEEE_F32LE, {3, 13}, H5P_DEFAULT, H5T_NATIVE_FLOAT, rows.data());
  dataset("action", H5T_IEEE_F32LE, {3, 13}, H5P_DEFAULT, H5T_NATIVE_FLOAT, rows.data());
  dataset("observations/images/cam_high", H5T_STD_U8LE, {3, 4, 5, 3}, camera, H5T_NATIVE_UCHAR, pixels.data());
  H5Fclose(file);
  return path;
}

// Contiguous and compact storage read; a contiguous size other than the shape's, compression
// and external files are refused before HDF5 reads a frame.
TEST(EpisodeFile, ChecksContiguousAndCompactStorageAndRefusesFiltersAndExternalFiles) {
  const fs::path dir = temp_dir("storage");
  auto last_pixel = [](const fs::path& path) {
    EpisodeReader reader(path.string());
    cv::Mat rgb;
    reader.read_rgb(0, 2, rgb);
    return rgb.at<cv::Vec3b>(3, 4)[2];
  };
  const fs::path contiguous = write_with_camera_storage(dir / "contiguous.hdf5", H5P_DEFAULT);
  EXPECT_EQ(last_pixel(contiguous), 179);
  const hid_t properties = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_layout(properties, H5D_COMPACT);
  EXPECT_EQ(last_pixel(write_with_camera_storage(dir / "compact.hdf5", properties)), 179);

  // The contiguous layout message: version 3, class 1, the data's address, its size (8 bytes each).
  haddr_t address = HADDR_UNDEF;
  {
    const hid_t file = H5Fopen(contiguous.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t camera = H5Dopen2(file, "observations/images/cam_high", H5P_DEFAULT);
    address = H5Dget_offset(camera);
    H5Dclose(camera);
    H5Fclose(file);
  }
  std::ifstream in(contiguous, std::ios::binary);
  std::string bytes(std::istreambuf_iterator<char>(in), {});
  const std::size_t layout = bytes.find("\x03\x01" + little_endian_bytes({address, 180}, 8));
  ASSERT_NE(layout, std::string::npos);
  bytes[layout + 10] = static_cast<char>(120);
  std::ofstream(dir / "short_contiguous.hdf5", std::ios::binary) << bytes;
  expect_rejected(dir / "short_contiguous.hdf5", "cam_high: contiguous data of 120 bytes where its shape needs 180");

  H5Pset_layout(properties, H5D_CHUNKED);
  const hsize_t chunk[] = {1, 4, 5, 3};
  H5Pset_chunk(properties, 4, chunk);
  H5Pset_deflate(properties, 6);
  expect_rejected(write_with_camera_storage(dir / "deflate.hdf5", properties),
                  "cam_high: HDF5 filters (compression): not supported");
  H5Pclose(properties);

  const hid_t external = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_external(external, (dir / "frames.raw").c_str(), 0, H5F_UNLIMITED);
  expect_rejected(write_with_camera_storage(dir / "external.hdf5", external),
                  "cam_high: data in external files: not supported");
  H5Pclose(external);
}

TEST(EpisodeFile, WriterRejectsWrongSizes) {
  const fs::path path = temp_dir("writer_reject") / "episode.hdf5";
  EXPECT_THROW(EpisodeWriter(path.string(), {}, 13, true), Error);
  EXPECT_THROW(EpisodeWriter(path.string(), {{"a/b", 4, 4}}, 13, true), Error);
  EXPECT_THROW(EpisodeWriter(path.string(), {{"cam", 4, 4}, {"cam", 4, 4}}, 13, true), Error);
  EpisodeWriter writer(path.string(), {{"cam", 4, 5}}, 3, false);
  std::vector<double> row(3, 0.0), long_row(4, 0.0);
  EXPECT_THROW(writer.append(std::vector<cv::Mat>{test_frame(0, 0, 5, 4)}, row, row), Error);  // 4x5 vs 5x4
  EXPECT_THROW(writer.append(std::vector<cv::Mat>{test_frame(0, 0, 4, 5)}, long_row, row), Error);
  EXPECT_THROW(writer.append(std::vector<cv::Mat>{}, row, row), Error);
  writer.append(std::vector<cv::Mat>{test_frame(0, 0, 4, 5)}, row, row);
  writer.close();
  EpisodeReader reader(path.string());
  EXPECT_EQ(reader.length(), 1u);
  EXPECT_FALSE(reader.sim());
  EXPECT_EQ(reader.task(), "");
}

TEST(EpisodeFile, ReadsTheTorchReferencesSyntheticEpisodes) {
  if (!python_has_h5py()) GTEST_SKIP() << "/usr/bin/python3 has no h5py";
  const fs::path dir = temp_dir("synthetic");
  const std::string command = "cd " + torch_reference_dir().string() +
                              " && /usr/bin/python3 -m omniadapt.synthetic " + dir.string() +
                              " --episodes 2 --length 9 --image-size 32x40 --task pour >/dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  for (int e = 0; e < 2; ++e) {
    EpisodeReader reader((dir / ("episode_" + std::to_string(e) + ".hdf5")).string());
    EXPECT_EQ(reader.length(), 9u);
    EXPECT_EQ(reader.qpos_dim(), 13u);
    EXPECT_TRUE(reader.sim());
    EXPECT_EQ(reader.task(), "pour");
    ASSERT_EQ(reader.cameras().size(), 2u);
    EXPECT_EQ(reader.cameras()[0].name, "cam_high");
    EXPECT_EQ(reader.cameras()[0].height, 32);
    EXPECT_EQ(reader.cameras()[0].width, 40);
    // synthetic.py writes qpos = traj[:-1], action = traj[1:] (float32).
    std::vector<double> qpos(13), previous_action(13);
    for (std::size_t t = 0; t < 9; ++t) {
      reader.read_qpos(t, qpos);
      if (t > 0) {
        for (int d = 0; d < 13; ++d) EXPECT_EQ(qpos[d], previous_action[d]) << "t " << t << " d " << d;
      }
      reader.read_action(t, previous_action);
      for (int d = 0; d < 13; ++d) EXPECT_EQ(static_cast<double>(static_cast<float>(qpos[d])), qpos[d]);
    }
    // Its frames are noise below 40 plus one 8x8 square at 255 in the camera's channel.
    cv::Mat rgb;
    reader.read_rgb(0, 3, rgb);
    double low = 0, high = 0;
    std::vector<cv::Mat> channels;
    cv::split(rgb, channels);
    cv::minMaxLoc(channels[0], &low, &high);
    EXPECT_EQ(high, 255);
    EXPECT_EQ(cv::countNonZero(channels[0] == 255), 64);
  }
}

TEST(EpisodeFile, ReadsAnActStyleFloat32FileAndH5pyReadsOurs) {
  if (!python_has_h5py()) GTEST_SKIP() << "/usr/bin/python3 has no h5py";
  const fs::path dir = temp_dir("h5py");
  // As ACT's record_sim_episodes.py writes: float32 qpos/qvel/action (14-D), chunked images.
  const std::string writer = R"(
import h5py, numpy as np
T, D = 6, 14
with h5py.File(")" + (dir / "act.hdf5").string() + R"(", "w") as root:
    root.attrs["sim"] = True
    obs = root.create_group("observations")
    image = obs.create_group("images")
    for c, cam in enumerate(["top", "angle"]):
        ds = image.create_dataset(cam, (T, 12, 16, 3), dtype="uint8", chunks=(1, 12, 16, 3))
        t, y, x, ch = np.meshgrid(np.arange(T), np.arange(12), np.arange(16), np.arange(3), indexing="ij")
        ds[...] = ((t * 11 + y * 5 + x * 3 + ch * 70 + c) % 256).astype(np.uint8)
    obs.create_dataset("qpos", data=(np.arange(T * D).reshape(T, D) * 0.1).astype(np.float32))
    obs.create_dataset("qvel", (T, D))
    root.create_dataset("action", data=(np.arange(T * D).reshape(T, D) * -0.5).astype(np.float32))
)";
  ASSERT_EQ(run_python(writer, dir), 0);
  EpisodeReader reader((dir / "act.hdf5").string());
  EXPECT_EQ(reader.length(), 6u);
  EXPECT_EQ(reader.qpos_dim(), 14u);
  EXPECT_EQ(reader.action_dim(), 14u);
  EXPECT_TRUE(reader.sim());
  ASSERT_EQ(reader.cameras().size(), 2u);
  EXPECT_EQ(reader.cameras()[0].name, "angle");  // by name
  EXPECT_EQ(reader.cameras()[1].name, "top");
  std::vector<double> qpos(14), action(14);
  reader.read_qpos(4, qpos);
  reader.read_action(4, action);
  for (int d = 0; d < 14; ++d) {
    EXPECT_EQ(qpos[d], static_cast<double>(static_cast<float>((4 * 14 + d) * 0.1)));
    EXPECT_EQ(action[d], (4 * 14 + d) * -0.5);
  }
  cv::Mat rgb;
  reader.read_rgb(1, 5, rgb);  // "top", c = 0
  for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(rgb.at<cv::Vec3b>(7, 9)[ch], (5 * 11 + 7 * 5 + 9 * 3 + ch * 70) % 256);

  // h5py reads what we write: dtypes, shapes, values, and sim as a numpy bool.
  const fs::path ours = dir / "ours.hdf5";
  write_test_episode(ours.string(), 4);
  const std::string checker = R"(
import sys, h5py, numpy as np
with h5py.File(")" + ours.string() + R"(", "r") as f:
    assert f.attrs["sim"] is np.True_ or f.attrs["sim"] == True, repr(f.attrs["sim"])
    assert isinstance(f.attrs["sim"], np.bool_), type(f.attrs["sim"])
    assert f.attrs["task"] == "pick", f.attrs["task"]
    img = f["/observations/images/cam_high"]
    assert img.dtype == np.uint8 and img.shape == (4, 6, 8, 3), (img.dtype, img.shape)
    assert img.maxshape[0] is None
    q = f["/observations/qpos"][()]
    a = f["/action"][()]
    assert q.dtype == np.float64 and q.shape == (4, 13) and a.shape == (4, 13)
    t, d = 3, 5
    assert q[t, d] == 0.25 * t - 0.01 * d + 1e-9 * t * d, q[t, d]
    assert a[t, d] == -0.5 * t + 0.125 * d
    # pixel (y=2, x=3) of frame 1 of cam_high (camera 1): stored R, G, B
    y, x, t = 2, 3, 1
    assert list(img[t, y, x]) == [(255 - t - x * y) % 256, (t + y + 2 * x + 1) % 256, (t * 7 + y * 3 + x + 50) % 256], img[t, y, x]
)";
  EXPECT_EQ(run_python(checker, dir), 0);
}

// ALOHA's compressed layout: every frame a JPEG row, zero-padded to the longest; qpos/action
// float32 as h5py's default; compress_len [cameras, T]; attribute compress.
void write_compressed_episode(const fs::path& path, int length, bool corrupt_last) {
  std::vector<std::vector<uchar>> jpegs;
  std::size_t padded = 0;
  for (int t = 0; t < length; ++t) {
    cv::Mat frame(48, 64, CV_8UC3);
    for (int y = 0; y < 48; ++y) {
      for (int x = 0; x < 64; ++x) frame.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 4, y * 5, 40 + t * 20);
    }
    std::vector<uchar> jpeg;
    cv::imencode(".jpg", frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
    if (corrupt_last && t == length - 1) std::fill(jpeg.begin() + 2, jpeg.end(), 0x5a);
    padded = std::max(padded, jpeg.size());
    jpegs.push_back(std::move(jpeg));
  }
  std::vector<uchar> rows(static_cast<std::size_t>(length) * padded, 0);
  for (int t = 0; t < length; ++t) std::copy(jpegs[t].begin(), jpegs[t].end(), rows.begin() + t * padded);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(H5Gcreate2(file, "observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Gclose(H5Gcreate2(file, "observations/images", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  auto write = [&](const char* name, hid_t file_type, hid_t memory_type, std::vector<hsize_t> dims, const void* data) {
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t dataset = H5Dcreate2(file, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(dataset);
    H5Sclose(space);
  };
  const hsize_t t_rows = static_cast<hsize_t>(length);
  write("observations/images/cam_high", H5T_STD_U8LE, H5T_NATIVE_UINT8, {t_rows, padded}, rows.data());
  std::vector<float> qpos(static_cast<std::size_t>(length) * 14);
  for (std::size_t i = 0; i < qpos.size(); ++i) qpos[i] = 0.5f * static_cast<float>(i);
  write("observations/qpos", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {t_rows, 14}, qpos.data());
  write("action", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {t_rows, 14}, qpos.data());
  std::vector<float> lengths;
  for (const auto& jpeg : jpegs) lengths.push_back(static_cast<float>(jpeg.size()));
  write("compress_len", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {1, t_rows}, lengths.data());
  H5Fclose(file);
}

TEST(EpisodeFile, ReadsAlohasJpegCompressedEpisodes) {
  const fs::path dir = temp_dir("compressed");
  write_compressed_episode(dir / "aloha.hdf5", 4, false);
  EpisodeReader reader((dir / "aloha.hdf5").string());
  EXPECT_EQ(reader.length(), 4u);
  EXPECT_EQ(reader.qpos_dim(), 14u);
  ASSERT_EQ(reader.cameras().size(), 1u);
  EXPECT_EQ(reader.cameras()[0].height, 48);
  EXPECT_EQ(reader.cameras()[0].width, 64);
  cv::Mat rgb;
  for (int t = 0; t < 4; ++t) {
    reader.read_rgb(0, t, rgb);
    ASSERT_EQ(rgb.size(), cv::Size(64, 48));
    // JPEG is lossy: the smooth test picture comes back within a few levels. Channel order
    // is the encoded one (what cv2.imencode got is what ACT's loader gets back).
    const cv::Vec3b centre = rgb.at<cv::Vec3b>(24, 32);
    EXPECT_NEAR(centre[0], 32 * 4, 6);
    EXPECT_NEAR(centre[1], 24 * 5, 6);
    EXPECT_NEAR(centre[2], 40 + t * 20, 6);
  }
  std::vector<double> qpos(14);
  reader.read_qpos(1, qpos);
  EXPECT_EQ(qpos[3], 0.5 * 17);

  write_compressed_episode(dir / "corrupt.hdf5", 3, true);
  EpisodeReader corrupt((dir / "corrupt.hdf5").string());
  reader.read_rgb(0, 0, rgb);
  EXPECT_THROW(corrupt.read_rgb(0, 2, rgb), Error);
}

TEST(Hdf5Camera, ServesAnEpisodesFramesInOrderAsBgr) {
  const fs::path dir = temp_dir("camera");
  write_test_episode((dir / "episode_0.hdf5").string(), 3);
  SimulatedClock clock;
  CameraContext context;
  context.clock = &clock;
  context.config_dir = dir.string();  // the path below is relative to it

  const YAML::Node spec = YAML::Load("{name: wrist, source: hdf5, path: episode_0.hdf5, camera: cam_wrist}");
  std::unique_ptr<Camera> camera = open_camera(Params(spec, "cameras[0]"), context);
  EXPECT_EQ(camera->name(), "wrist");
  Frame frame;
  for (int t = 0; t < 3; ++t) {
    ASSERT_TRUE(camera->grab(100 + t, frame));
    EXPECT_EQ(frame.sequence, static_cast<std::uint64_t>(t));
    EXPECT_EQ(frame.stamp, 100 + t);
    EXPECT_EQ(cv::norm(frame.bgr, test_frame(0, t, 4, 5), cv::NORM_INF), 0) << "frame " << t;
  }
  EXPECT_FALSE(camera->grab(200, frame));  // the end, no loop

  const YAML::Node looping = YAML::Load("{name: cam_high, source: hdf5, path: episode_0.hdf5, loop: true}");
  camera = open_camera(Params(looping, "cameras[1]"), context);
  for (int t = 0; t < 7; ++t) {
    ASSERT_TRUE(camera->grab(t, frame));
    EXPECT_EQ(cv::norm(frame.bgr, test_frame(1, t % 3, 6, 8), cv::NORM_INF), 0) << "grab " << t;
  }
  EXPECT_EQ(frame.sequence, 6u);

  auto message = [&](const std::string& yaml) {
    try {
      open_camera(Params(YAML::Load(yaml), "cameras[2]"), context);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("{name: x, source: hdf5, path: episode_0.hdf5}").find("cameras[2].camera: "), std::string::npos);
  EXPECT_NE(message("{name: cam_high, source: hdf5, path: nothing.hdf5}").find("cameras[2].path: "), std::string::npos);
  EXPECT_NE(message("{name: cam_high, source: hdf5, path: episode_0.hdf5, lop: true}").find("lop"), std::string::npos);
}

}  // namespace
}  // namespace omni::robot
