#include "record/episode_file.h"

#include <hdf5.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <set>
#include <utility>

#include "omni/durable_file.h"
#include "record/hdf5_dataset_storage.h"
#include "record/hdf5_global_heap.h"
#include "record/hdf5_handle.h"
#include "record/hdf5_object_header.h"

namespace omni::robot {

namespace {

// HDF5 prints its error stack to stderr by default; we report errors ourselves. The setting
// is per thread in the thread-safe build Debian ships, so every entry point calls this.
void silence_hdf5_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The innermost message of HDF5's error stack ("truncated file: eof = ..."), then cleared.
std::string hdf5_error_detail() {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* error, void* data) -> herr_t {
        if (n == 0 && error->desc != nullptr) *static_cast<std::string*>(data) = error->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail.empty() ? std::string() : " (" + detail + ")";
}

[[noreturn]] void fail(const std::string& path, const std::string& problem) { throw Error(path + ": " + problem); }

// Throws with HDF5's own detail when an HDF5 call returned a negative id/status.
hid_t checked(hid_t id, const std::string& path, const std::string& what) {
  if (id < 0) fail(path, what + hdf5_error_detail());
  return id;
}

H5Handle checked_handle(hid_t id, H5Handle::Closer closer, const std::string& path, const std::string& what) {
  return H5Handle(checked(id, path, what), closer);
}

bool link_exists(hid_t where, const char* name) {
  const htri_t exists = H5Lexists(where, name, H5P_DEFAULT);
  H5Eclear2(H5E_DEFAULT);
  return exists > 0;
}

// The object's address and type only: the other fields (H5Oget_info_by_name) read its
// header's storage, a group's heaps included, before check_object_header has walked them.
herr_t object_info(hid_t where, const char* name, H5O_info_t& info) {
  return H5Oget_info_by_name2(where, name, &info, H5O_INFO_BASIC, H5P_DEFAULT);
}

constexpr int kMaxRank = 4;

// A dataset whose first dimension grows by one row per append (a chunk of `chunk_rows`).
struct ExtendibleDataset {
  H5Handle dataset, memory_space;
  int rank = 0;
  std::array<hsize_t, kMaxRank> dims{}, start{}, count{};
  hid_t memory_type = -1;

  void create(hid_t where, const char* name, hid_t file_type, hid_t native_type, std::span<const hsize_t> row,
              hsize_t chunk_rows, const std::string& path) {
    rank = static_cast<int>(row.size()) + 1;
    memory_type = native_type;
    std::array<hsize_t, kMaxRank> max_dims{}, chunk{};
    dims[0] = 0;
    max_dims[0] = H5S_UNLIMITED;
    chunk[0] = chunk_rows;
    count[0] = 1;
    for (std::size_t i = 0; i < row.size(); ++i) {
      dims[i + 1] = max_dims[i + 1] = chunk[i + 1] = count[i + 1] = row[i];
    }
    const std::string what = std::string("cannot create dataset ") + name;
    H5Handle space = checked_handle(H5Screate_simple(rank, dims.data(), max_dims.data()), H5Sclose, path, what);
    H5Handle properties = checked_handle(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, path, what);
    checked(H5Pset_chunk(properties.get(), rank, chunk.data()), path, what);
    // No modification times in the object headers: the same recording gives the same bytes.
    checked(H5Pset_obj_track_times(properties.get(), false), path, what);
    dataset = checked_handle(H5Dcreate2(where, name, file_type, space.get(), H5P_DEFAULT, properties.get(), H5P_DEFAULT),
                             H5Dclose, path, what);
    memory_space = checked_handle(H5Screate_simple(rank, count.data(), nullptr), H5Sclose, path, what);
  }

  void append(const void* row, const std::string& path, const char* name) {
    const std::string what = std::string("cannot append to ") + name;
    start[0] = dims[0];
    dims[0] += 1;
    checked(H5Dset_extent(dataset.get(), dims.data()), path, what);
    H5Handle file_space = checked_handle(H5Dget_space(dataset.get()), H5Sclose, path, what);
    checked(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), path,
            what);
    checked(H5Dwrite(dataset.get(), memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, row), path, what);
  }
};

// A scalar attribute on `where`.
void write_attribute(hid_t where, const char* name, hid_t type, const void* value, const std::string& path) {
  const std::string what = std::string("cannot write attribute ") + name;
  H5Handle space = checked_handle(H5Screate(H5S_SCALAR), H5Sclose, path, what);
  H5Handle attribute =
      checked_handle(H5Acreate2(where, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, path, what);
  checked(H5Awrite(attribute.get(), type, value), path, what);
}

// h5py's bool: an enum over int8 with members FALSE = 0 and TRUE = 1 (so h5py reads numpy.bool_).
H5Handle h5py_bool_type(const std::string& path) {
  H5Handle type = checked_handle(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose, path, "cannot make the bool type");
  const std::int8_t no = 0, yes = 1;
  checked(H5Tenum_insert(type.get(), "FALSE", &no), path, "cannot make the bool type");
  checked(H5Tenum_insert(type.get(), "TRUE", &yes), path, "cannot make the bool type");
  return type;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Writer

struct EpisodeWriter::Impl {
  std::string path;
  std::vector<EpisodeCamera> cameras;
  std::size_t dim = 0;
  std::size_t length = 0;
  H5Handle file, observations, images;
  std::vector<ExtendibleDataset> image_datasets;
  std::vector<cv::Mat> rgb;  // per camera, reused
  ExtendibleDataset qpos, action;

  // Closes the file; publish: fsync PATH.tmp and rename it to PATH (else it stays .tmp).
  void close(bool publish) {
    // Datasets and groups first: the file closes for real only when nothing in it is open.
    image_datasets.clear();
    qpos = {};
    action = {};
    images.reset();
    observations.reset();
    if (!file.valid()) return;
    const hid_t id = file.get();
    const herr_t status = H5Fflush(id, H5F_SCOPE_GLOBAL);
    file.reset();
    if (status < 0) fail(path, "cannot flush the file" + hdf5_error_detail());
    if (!publish) return;
    publish_file_durably(path + ".tmp", path);
  }
};

EpisodeWriter::EpisodeWriter(const std::string& path, std::vector<EpisodeCamera> cameras, std::size_t dim, bool sim,
                             const std::string& task)
    : impl_(std::make_unique<Impl>()) {
  silence_hdf5_errors();
  Impl& w = *impl_;
  w.path = path;
  w.cameras = std::move(cameras);
  w.dim = dim;
  if (w.cameras.empty()) fail(path, "an episode needs at least one camera");
  if (dim == 0) fail(path, "an episode needs a non-empty state vector");
  std::set<std::string> names;
  for (const EpisodeCamera& camera : w.cameras) {
    if (camera.name.empty() || camera.name.find('/') != std::string::npos || camera.name == "." ||
        !names.insert(camera.name).second) {
      fail(path, "camera name '" + camera.name + "' is empty, repeated or contains '/'");
    }
    if (camera.height <= 0 || camera.width <= 0) fail(path, "camera '" + camera.name + "' has no frame size");
  }

  // Written as PATH.tmp, renamed to PATH by close(): no partial episode carries the final name.
  w.file = checked_handle(H5Fcreate((path + ".tmp").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, path,
                          "cannot create the file");
  const H5Handle bool_type = h5py_bool_type(path);
  const std::int8_t sim_value = sim ? 1 : 0;
  write_attribute(w.file.get(), "sim", bool_type.get(), &sim_value, path);
  if (!task.empty()) {
    H5Handle string_type = checked_handle(H5Tcopy(H5T_C_S1), H5Tclose, path, "cannot make the string type");
    checked(H5Tset_size(string_type.get(), H5T_VARIABLE), path, "cannot make the string type");
    checked(H5Tset_cset(string_type.get(), H5T_CSET_UTF8), path, "cannot make the string type");
    const char* text = task.c_str();
    write_attribute(w.file.get(), "task", string_type.get(), &text, path);
  }

  H5Handle group_properties =
      checked_handle(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, path, "cannot create /observations");
  checked(H5Pset_obj_track_times(group_properties.get(), false), path, "cannot create /observations");
  w.observations =
      checked_handle(H5Gcreate2(w.file.get(), "observations", H5P_DEFAULT, group_properties.get(), H5P_DEFAULT),
                     H5Gclose, path, "cannot create /observations");
  w.images = checked_handle(H5Gcreate2(w.observations.get(), "images", H5P_DEFAULT, group_properties.get(), H5P_DEFAULT),
                            H5Gclose, path, "cannot create /observations/images");
  w.image_datasets.resize(w.cameras.size());
  w.rgb.resize(w.cameras.size());
  for (std::size_t c = 0; c < w.cameras.size(); ++c) {
    const EpisodeCamera& camera = w.cameras[c];
    const std::array<hsize_t, 3> row{static_cast<hsize_t>(camera.height), static_cast<hsize_t>(camera.width), 3};
    // One chunk per frame, as ACT writes them: appending a frame touches one chunk.
    w.image_datasets[c].create(w.images.get(), camera.name.c_str(), H5T_STD_U8LE, H5T_NATIVE_UINT8, row, 1, path);
    w.rgb[c].create(camera.height, camera.width, CV_8UC3);
  }
  const std::array<hsize_t, 1> row{static_cast<hsize_t>(dim)};
  w.qpos.create(w.observations.get(), "qpos", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, row, 64, path);
  w.action.create(w.file.get(), "action", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, row, 64, path);
}

EpisodeWriter::~EpisodeWriter() {
  try {
    impl_->close(false);
  } catch (const Error&) {
  }
}

void EpisodeWriter::append(std::span<const cv::Mat> bgr_frames, std::span<const double> qpos,
                           std::span<const double> action) {
  silence_hdf5_errors();
  Impl& w = *impl_;
  if (!w.file.valid()) fail(w.path, "append after close");
  if (bgr_frames.size() != w.cameras.size()) {
    fail(w.path, "append got " + std::to_string(bgr_frames.size()) + " frames for " +
                     std::to_string(w.cameras.size()) + " cameras");
  }
  if (qpos.size() != w.dim || action.size() != w.dim) {
    fail(w.path, "append got qpos/action of " + std::to_string(qpos.size()) + "/" + std::to_string(action.size()) +
                     " values, the episode has " + std::to_string(w.dim));
  }
  for (std::size_t c = 0; c < w.cameras.size(); ++c) {
    const cv::Mat& frame = bgr_frames[c];
    const EpisodeCamera& camera = w.cameras[c];
    if (frame.type() != CV_8UC3 || frame.rows != camera.height || frame.cols != camera.width) {
      fail(w.path, "camera '" + camera.name + "': frame is " + std::to_string(frame.cols) + "x" +
                       std::to_string(frame.rows) + " type " + std::to_string(frame.type()) + ", expected " +
                       std::to_string(camera.width) + "x" + std::to_string(camera.height) + " CV_8UC3");
    }
  }
  for (std::size_t c = 0; c < w.cameras.size(); ++c) {
    cv::cvtColor(bgr_frames[c], w.rgb[c], cv::COLOR_BGR2RGB);
    w.image_datasets[c].append(w.rgb[c].data, w.path, w.cameras[c].name.c_str());
  }
  w.qpos.append(qpos.data(), w.path, "/observations/qpos");
  w.action.append(action.data(), w.path, "/action");
  ++w.length;
}

void EpisodeWriter::flush() {
  silence_hdf5_errors();
  if (!impl_->file.valid()) return;
  checked(H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL), impl_->path, "cannot flush the file");
}

void EpisodeWriter::close() {
  silence_hdf5_errors();
  impl_->close(true);
}

std::size_t EpisodeWriter::length() const { return impl_->length; }
const std::string& EpisodeWriter::path() const { return impl_->path; }

// ---------------------------------------------------------------------------------------------
// Reader

namespace {

// A dataset opened for reading rows (or frames) along its first dimension.
struct RowDataset {
  H5Handle dataset, file_space, memory_space;
  int rank = 0;
  std::array<hsize_t, kMaxRank> dims{}, start{}, count{};

  void read(std::size_t t, hid_t memory_type, void* out, const std::string& path, const std::string& name) {
    start[0] = t;
    checked(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr), path,
            "cannot select row " + std::to_string(t) + " of " + name);
    checked(H5Dread(dataset.get(), memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out), path,
            "cannot read row " + std::to_string(t) + " of " + name);
  }
};

// Opens `name` under `where` as a dataset of `rank` dimensions (one of `rank` and `other_rank`,
// when that is not 0); the dtype is checked by the caller.
RowDataset open_rows(hid_t where, const std::string& name, int rank, const std::string& path, const std::string& shown,
                     int other_rank = 0) {
  if (!link_exists(where, name.c_str())) fail(path, "not an ACT episode: no " + shown);
  H5O_info_t info{};
  if (object_info(where, name.c_str(), info) < 0 || info.type != H5O_TYPE_DATASET) {
    H5Eclear2(H5E_DEFAULT);
    fail(path, "not an ACT episode: " + shown + " is not a dataset");
  }
  check_object_header(where, path, info.addr, shown);
  RowDataset rows;
  rows.dataset = checked_handle(H5Dopen2(where, name.c_str(), H5P_DEFAULT), H5Dclose, path, "cannot open " + shown);
  check_dataset_storage(rows.dataset.get(), path, shown);
  rows.file_space = checked_handle(H5Dget_space(rows.dataset.get()), H5Sclose, path, "cannot open " + shown);
  const int actual_rank = H5Sget_simple_extent_ndims(rows.file_space.get());
  if (actual_rank != rank && (other_rank == 0 || actual_rank != other_rank)) {
    fail(path, shown + " has " + std::to_string(actual_rank) + " dimensions, expected " + std::to_string(rank));
  }
  rank = actual_rank;
  rows.rank = rank;
  H5Sget_simple_extent_dims(rows.file_space.get(), rows.dims.data(), nullptr);
  rows.count[0] = 1;
  for (int i = 1; i < rank; ++i) rows.count[i] = rows.dims[i];
  rows.memory_space =
      checked_handle(H5Screate_simple(rank, rows.count.data(), nullptr), H5Sclose, path, "cannot open " + shown);
  return rows;
}

std::string shape_text(const RowDataset& rows) {
  std::string text = "[";
  for (int i = 0; i < rows.rank; ++i) text += (i ? ", " : "") + std::to_string(rows.dims[i]);
  return text + "]";
}

// The dataset's element type must be `klass` (and, for integers, unsigned bytes).
void require_dtype(const RowDataset& rows, H5T_class_t klass, const std::string& path, const std::string& shown,
                   const char* expected) {
  H5Handle type = checked_handle(H5Dget_type(rows.dataset.get()), H5Tclose, path, "cannot read the type of " + shown);
  const H5T_class_t actual = H5Tget_class(type.get());
  bool ok = actual == klass;
  if (ok && klass == H5T_INTEGER) ok = H5Tget_size(type.get()) == 1 && H5Tget_sign(type.get()) == H5T_SGN_NONE;
  if (ok && klass == H5T_FLOAT) ok = H5Tget_size(type.get()) == 4 || H5Tget_size(type.get()) == 8;
  if (!ok) fail(path, shown + " is not " + expected);
}

std::vector<std::string> member_names(hid_t group, const std::string& path) {
  std::vector<std::string> names;
  const herr_t status = H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &names);
  checked(status, path, "cannot list /observations/images");
  return names;
}

// The sim attribute: h5py's bool enum, or any integer. Absent: false.
bool read_sim(hid_t file, const std::string& path) {
  if (H5Aexists(file, "sim") <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return false;
  }
  H5Handle attribute = checked_handle(H5Aopen(file, "sim", H5P_DEFAULT), H5Aclose, path, "cannot open attribute sim");
  H5Handle space = checked_handle(H5Aget_space(attribute.get()), H5Sclose, path, "cannot open attribute sim");
  if (H5Sget_simple_extent_npoints(space.get()) != 1) fail(path, "attribute sim is not a single value");
  H5Handle type = checked_handle(H5Aget_type(attribute.get()), H5Tclose, path, "cannot open attribute sim");
  const H5T_class_t klass = H5Tget_class(type.get());
  if (klass == H5T_ENUM || klass == H5T_BITFIELD) {
    // Read as stored (the file's own type: no conversion), any byte order: only zero or not
    // matters. An enum whose size is not its base type's is malformed: HDF5 1.10.8 then
    // overflows its member table when it compares or converts the type (found by the
    // episode_file fuzz target, tests/fuzz/regressions/episode_file/), so it is refused first.
    std::array<unsigned char, 16> bytes{};
    const size_t size = H5Tget_size(type.get());
    if (size == 0 || size > bytes.size()) fail(path, "attribute sim is not a bool");
    if (klass == H5T_ENUM) {
      H5Handle base = checked_handle(H5Tget_super(type.get()), H5Tclose, path, "attribute sim: malformed enum");
      if (H5Tget_size(base.get()) != size || H5Tget_nmembers(type.get()) < 0) fail(path, "attribute sim: malformed enum");
    }
    checked(H5Aread(attribute.get(), type.get(), bytes.data()), path, "cannot read attribute sim");
    for (unsigned char b : bytes) {
      if (b != 0) return true;
    }
    return false;
  }
  if (klass == H5T_INTEGER) {
    std::int64_t value = 0;
    checked(H5Aread(attribute.get(), H5T_NATIVE_INT64, &value), path, "cannot read attribute sim");
    return value != 0;
  }
  fail(path, "attribute sim is not a bool or an integer");
}

// The optional task attribute (a variable or fixed-length string); empty if absent or not text.
std::string read_task(hid_t file, const std::string& path) {
  if (H5Aexists(file, "task") <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return {};
  }
  H5Handle attribute = checked_handle(H5Aopen(file, "task", H5P_DEFAULT), H5Aclose, path, "cannot open attribute task");
  H5Handle type = checked_handle(H5Aget_type(attribute.get()), H5Tclose, path, "cannot open attribute task");
  H5Handle space = checked_handle(H5Aget_space(attribute.get()), H5Sclose, path, "cannot open attribute task");
  if (H5Tget_class(type.get()) != H5T_STRING || H5Sget_simple_extent_npoints(space.get()) != 1) return {};
  if (H5Tis_variable_str(type.get()) > 0) {
    check_variable_length_string(file, attribute.get(), path, "task");
    H5Handle memory = checked_handle(H5Tcopy(H5T_C_S1), H5Tclose, path, "cannot read attribute task");
    H5Tset_size(memory.get(), H5T_VARIABLE);
    H5Tset_cset(memory.get(), H5Tget_cset(type.get()));
    char* text = nullptr;
    checked(H5Aread(attribute.get(), memory.get(), &text), path, "cannot read attribute task");
    std::string task = text != nullptr ? text : "";
    H5free_memory(text);
    return task;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > 4096) return {};
  std::string task(size, '\0');
  checked(H5Aread(attribute.get(), type.get(), task.data()), path, "cannot read attribute task");
  task.resize(std::strlen(task.c_str()));
  return task;
}

constexpr hsize_t kMaxImageSide = 16384;
constexpr hsize_t kMaxDim = 4096;

}  // namespace

struct EpisodeReader::Impl {
  std::string path;
  H5Handle file;
  std::vector<EpisodeCamera> cameras;
  std::vector<RowDataset> images;
  std::vector<bool> compressed;          // per camera: ALOHA's JPEG rows [T, padded bytes]
  std::vector<unsigned char> encoded;    // one compressed row, reused
  RowDataset qpos, action;
  std::size_t length = 0;
  bool sim = false;
  std::string task;
  cv::Mat rgb;  // read_bgr's scratch
};

EpisodeReader::EpisodeReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  silence_hdf5_errors();
  Impl& r = *impl_;
  r.path = path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail(path, "no such episode file");
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  H5Eclear2(H5E_DEFAULT);
  if (is_hdf5 <= 0) fail(path, "not an HDF5 file");
  r.file = checked_handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, path,
                          "cannot open the HDF5 file");
  const hid_t file = r.file.get();
  H5O_info_t root{};
  if (object_info(file, "/", root) < 0) {
    H5Eclear2(H5E_DEFAULT);
    fail(path, "cannot open the root group");
  }
  check_object_header(file, path, root.addr, "the root group");
  // Each group's header (its member names' heap) is checked before a path goes through it.
  for (const char* group : {"observations", "observations/images"}) {
    const std::string shown = std::string("/") + group;
    if (!link_exists(file, group)) fail(path, "not an ACT episode: no /observations/images group");
    H5O_info_t info{};
    if (object_info(file, group, info) < 0 || info.type != H5O_TYPE_GROUP) {
      H5Eclear2(H5E_DEFAULT);
      fail(path, "not an ACT episode: " + shown + " is not a group");
    }
    check_object_header(file, path, info.addr, shown);
  }
  H5Handle images = checked_handle(H5Gopen2(file, "observations/images", H5P_DEFAULT), H5Gclose, path,
                                   "cannot open /observations/images");

  r.qpos = open_rows(file, "observations/qpos", 2, path, "/observations/qpos");
  require_dtype(r.qpos, H5T_FLOAT, path, "/observations/qpos", "float32 or float64");
  r.action = open_rows(file, "action", 2, path, "/action");
  require_dtype(r.action, H5T_FLOAT, path, "/action", "float32 or float64");
  r.length = r.qpos.dims[0];
  if (r.action.dims[0] != r.length) {
    fail(path, "/action has " + std::to_string(r.action.dims[0]) + " rows, /observations/qpos " +
                   std::to_string(r.length));
  }
  if (r.qpos.dims[1] == 0 || r.qpos.dims[1] > kMaxDim || r.action.dims[1] == 0 || r.action.dims[1] > kMaxDim) {
    fail(path, "qpos/action shapes " + shape_text(r.qpos) + " / " + shape_text(r.action) + " are not usable");
  }

  const std::vector<std::string> names = member_names(images.get(), path);
  if (names.empty()) fail(path, "not an ACT episode: /observations/images has no camera");
  for (const std::string& name : names) {
    const std::string shown = "/observations/images/" + name;
    RowDataset frames = open_rows(images.get(), name, 4, path, shown, 2);
    require_dtype(frames, H5T_INTEGER, path, shown, "uint8");
    if (frames.dims[0] != r.length) {
      fail(path, shown + " has " + std::to_string(frames.dims[0]) + " frames, /observations/qpos " +
                     std::to_string(r.length) + " rows");
    }
    if (frames.rank == 2) {
      // ALOHA's compressed episodes: each row one JPEG (cv2.imencode), zero-padded to the
      // longest. Decoded frames keep the channel order they were encoded with, as ACT's own
      // loader (cv2.imdecode, no conversion) reads them. The first frame gives the size.
      if (frames.dims[1] == 0 || frames.dims[1] > kMaxImageSide * kMaxImageSide) {
        fail(path, shown + " has shape " + shape_text(frames) + ", not JPEG rows");
      }
      r.cameras.push_back({name, 0, 0});
      r.images.push_back(std::move(frames));
      r.compressed.push_back(true);
      if (r.length > 0) {
        cv::Mat first;
        decode_frame(r.cameras.size() - 1, 0, first);
        r.cameras.back().height = first.rows;
        r.cameras.back().width = first.cols;
      }
      continue;
    }
    if (frames.dims[3] != 3 || frames.dims[1] == 0 || frames.dims[2] == 0 || frames.dims[1] > kMaxImageSide ||
        frames.dims[2] > kMaxImageSide) {
      fail(path, shown + " has shape " + shape_text(frames) + ", expected [T, H, W, 3]");
    }
    r.cameras.push_back({name, static_cast<int>(frames.dims[1]), static_cast<int>(frames.dims[2])});
    r.images.push_back(std::move(frames));
    r.compressed.push_back(false);
  }
  r.sim = read_sim(file, path);
  r.task = read_task(file, path);
}

EpisodeReader::~EpisodeReader() = default;
EpisodeReader::EpisodeReader(EpisodeReader&&) noexcept = default;
EpisodeReader& EpisodeReader::operator=(EpisodeReader&&) noexcept = default;

const std::string& EpisodeReader::path() const { return impl_->path; }
std::size_t EpisodeReader::length() const { return impl_->length; }
std::size_t EpisodeReader::qpos_dim() const { return impl_->qpos.dims[1]; }
std::size_t EpisodeReader::action_dim() const { return impl_->action.dims[1]; }
bool EpisodeReader::sim() const { return impl_->sim; }
const std::string& EpisodeReader::task() const { return impl_->task; }
const std::vector<EpisodeCamera>& EpisodeReader::cameras() const { return impl_->cameras; }

std::size_t EpisodeReader::camera_index(const std::string& name) const {
  std::string known;
  for (std::size_t c = 0; c < impl_->cameras.size(); ++c) {
    if (impl_->cameras[c].name == name) return c;
    known += (c ? ", " : "") + impl_->cameras[c].name;
  }
  fail(impl_->path, "no camera '" + name + "' (the episode has: " + known + ")");
}

void EpisodeReader::read_rgb(std::size_t camera, std::size_t t, cv::Mat& out) {
  silence_hdf5_errors();
  Impl& r = *impl_;
  if (camera >= r.cameras.size()) fail(r.path, "camera index " + std::to_string(camera) + " out of range");
  if (t >= r.length) fail(r.path, "frame " + std::to_string(t) + " is past the end (" + std::to_string(r.length) + ")");
  if (r.compressed[camera]) {
    decode_frame(camera, t, out);
    return;
  }
  const EpisodeCamera& cam = r.cameras[camera];
  out.create(cam.height, cam.width, CV_8UC3);
  r.images[camera].read(t, H5T_NATIVE_UINT8, out.data, r.path, "/observations/images/" + cam.name);
}

void EpisodeReader::decode_frame(std::size_t camera, std::size_t t, cv::Mat& out) {
  Impl& r = *impl_;
  const EpisodeCamera& cam = r.cameras[camera];
  const std::string shown = "/observations/images/" + cam.name;
  RowDataset& rows = r.images[camera];
  r.encoded.resize(rows.dims[1]);
  rows.read(t, H5T_NATIVE_UINT8, r.encoded.data(), r.path, shown);
  const cv::Mat encoded(1, static_cast<int>(r.encoded.size()), CV_8UC1, r.encoded.data());
  bool decoded = false;
  try {
    // imdecode leaves `dst` as it was when the bytes are no image: start from an empty one.
    // (JPEG decoding allocates anyway; compressed episodes are for offline replay.)
    out.release();
    cv::imdecode(encoded, cv::IMREAD_COLOR, &out);
    decoded = !out.empty() && out.type() == CV_8UC3;
  } catch (const cv::Exception&) {
  }
  if (!decoded) fail(r.path, shown + ": frame " + std::to_string(t) + " is not a decodable JPEG");
  if (cam.height != 0 && (out.rows != cam.height || out.cols != cam.width)) {
    fail(r.path, shown + ": frame " + std::to_string(t) + " is " + std::to_string(out.cols) + "x" +
                     std::to_string(out.rows) + ", the first frame " + std::to_string(cam.width) + "x" +
                     std::to_string(cam.height));
  }
}

void EpisodeReader::read_bgr(std::size_t camera, std::size_t t, cv::Mat& out) {
  read_rgb(camera, t, impl_->rgb);
  cv::cvtColor(impl_->rgb, out, cv::COLOR_RGB2BGR);
}

void EpisodeReader::read_qpos(std::size_t t, std::span<double> out) {
  silence_hdf5_errors();
  Impl& r = *impl_;
  if (t >= r.length || out.size() != qpos_dim()) fail(r.path, "qpos row " + std::to_string(t) + ": bad row or size");
  r.qpos.read(t, H5T_NATIVE_DOUBLE, out.data(), r.path, "/observations/qpos");
}

void EpisodeReader::read_action(std::size_t t, std::span<double> out) {
  silence_hdf5_errors();
  Impl& r = *impl_;
  if (t >= r.length || out.size() != action_dim()) fail(r.path, "action row " + std::to_string(t) + ": bad row or size");
  r.action.read(t, H5T_NATIVE_DOUBLE, out.data(), r.path, "/action");
}

}  // namespace omni::robot
