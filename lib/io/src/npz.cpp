// .npz archives through libzip: np.savez writes stored members, np.savez_compressed deflated
// ones, each named "<key>.npy".
#include <zip.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "npy_header.h"
#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/io/npy.h"

namespace sh::io {
namespace {

struct ZipCloser {
  void operator()(zip_t* za) const { zip_discard(za); }  // read-only or abandoned writes
};
using ZipHandle = std::unique_ptr<zip_t, ZipCloser>;

struct ZipFileCloser {
  void operator()(zip_file_t* zf) const { zip_fclose(zf); }
};

std::string libzip_message(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string message = zip_error_strerror(&error);
  zip_error_fini(&error);
  return message;
}

bool starts_with(const std::string& bytes, const char* prefix, std::size_t n) {
  return bytes.size() >= n && std::memcmp(bytes.data(), prefix, n) == 0;
}

// libzip says only "Not a zip archive" when the end-of-central-directory record is missing;
// the first bytes tell a truncated archive (it still starts with a local file header) or a
// plain .npy from something else entirely.
std::string describe_not_a_zip(const std::filesystem::path& path) {
  char buf[8] = {0};
  std::ifstream in(path, std::ios::binary);
  in.read(buf, sizeof buf);
  const std::string head(buf, static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  if (starts_with(head, "PK\x03\x04", 4)) {
    return "truncated or damaged zip archive (its central directory is missing)";
  }
  if (starts_with(head, "\x93NUMPY", 6)) {
    return "not an npz (zip) archive: it is a single .npy array (use read_npy)";
  }
  return "not an npz (zip) archive";
}

std::string read_member(zip_t* za, zip_uint64_t index, const zip_stat_t& st, const std::string& where) {
  if ((st.valid & ZIP_STAT_ENCRYPTION_METHOD) && st.encryption_method != ZIP_EM_NONE) {
    throw Error(where, "member is encrypted");
  }
  std::unique_ptr<zip_file_t, ZipFileCloser> zf(zip_fopen_index(za, index, 0));
  if (!zf) throw Error(where, std::string("cannot open member: ") + zip_strerror(za));

  std::string out;
  // Reserve what the directory claims, but not blindly: a damaged directory may claim anything.
  constexpr zip_uint64_t kMaxReserve = zip_uint64_t(1) << 28;
  if (st.valid & ZIP_STAT_SIZE) out.reserve(static_cast<std::size_t>(std::min(st.size, kMaxReserve)));
  constexpr std::size_t kChunk = std::size_t(1) << 20;
  for (;;) {
    const std::size_t old = out.size();
    out.resize(old + kChunk);
    const zip_int64_t n = zip_fread(zf.get(), out.data() + old, kChunk);
    if (n < 0) {
      const std::string why = zip_file_strerror(zf.get());
      throw Error(where, "cannot read member: " + why + " (the archive is damaged or truncated)");
    }
    out.resize(old + static_cast<std::size_t>(n));
    if (n == 0) break;
  }
  if ((st.valid & ZIP_STAT_SIZE) && out.size() != st.size) {
    throw Error(where, "member is truncated (" + std::to_string(out.size()) + " of " +
                           std::to_string(st.size) + " bytes)");
  }
  return out;
}

// What np.savez writes for no arrays: an end-of-central-directory record alone. libzip does
// not write empty archives (zip_close removes the file instead).
std::string empty_zip() {
  std::string eocd = "PK\x05\x06";
  eocd.append(18, '\0');
  return eocd;
}

}  // namespace

const NpyArray& NpzFile::at(const std::string& key) const {
  const auto it = members.find(key);
  if (it == members.end()) throw Error(path, "missing array '" + key + "'");
  return it->second;
}

NpzFile read_npz(const std::filesystem::path& path) {
  const std::string file = path.string();
  require_file(path, /*non_empty=*/true);

  int code = 0;
  ZipHandle za(zip_open(file.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code));
  if (!za) {
    if (code == ZIP_ER_NOZIP) throw Error(file, describe_not_a_zip(path));
    if (code == ZIP_ER_INCONS) throw Error(file, "damaged zip archive (inconsistent headers)");
    throw Error(file, "cannot open zip archive: " + libzip_message(code));
  }

  NpzFile out;
  out.path = file;
  const zip_int64_t count = zip_get_num_entries(za.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(za.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_NAME)) {
      throw Error(file, std::string("cannot read the zip directory: ") + zip_strerror(za.get()));
    }
    const std::string name = st.name;
    if (!name.empty() && name.back() == '/') continue;  // a folder entry
    const bool is_npy = name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0;
    if (!is_npy) {
      out.warnings.push_back("skipped member '" + name + "' (not a .npy array)");
      continue;
    }
    const std::string key = name.substr(0, name.size() - 4);
    const std::string where = file + "[" + key + "]";
    const std::string bytes = read_member(za.get(), static_cast<zip_uint64_t>(i), st, where);
    if (bytes.empty()) throw Error(where, "empty member (expected a .npy array)");

    const detail::NpyHeader header = detail::parse_npy_header(bytes, where);
    if (header.descr_is_string && detail::is_object_descr(header.descr)) {
      out.warnings.push_back("skipped array '" + key + "' (pickled Python objects, dtype '" +
                             header.descr + "')");
      continue;
    }
    if (out.members.count(key) != 0) throw Error(where, "array appears twice in the archive");
    out.members.emplace(key, parse_npy(bytes, where));
  }
  return out;
}

void write_npz(const std::filesystem::path& path, const NpzMembers& members, bool compressed) {
  const std::string file = path.string();
  for (const auto& [key, array] : members) {
    if (key.empty() || key.find('\0') != std::string::npos) {
      throw std::invalid_argument("write_npz: bad array name '" + key + "'");
    }
  }
  if (members.empty()) {
    write_file_atomic(path, empty_zip());
    return;
  }
  // Serialise first: a bad array must fail before any file is touched.
  std::vector<std::pair<std::string, std::string>> entries;
  entries.reserve(members.size());
  for (const auto& [key, array] : members) entries.emplace_back(key + ".npy", serialize_npy(array));

  AtomicFile out(path);
  std::filesystem::create_directories(out.temp_path().parent_path());
  const std::string temp = out.temp_path().string();
  int code = 0;
  ZipHandle za(zip_open(temp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code));
  if (!za) throw Error(file, "cannot create zip archive: " + libzip_message(code));

  for (const auto& [name, bytes] : entries) {
    // libzip reads the buffer only in zip_close; `entries` outlives that, so no copy is needed.
    zip_source_t* source = zip_source_buffer(za.get(), bytes.data(), bytes.size(), 0);
    if (!source) throw Error(file, std::string("cannot add '") + name + "': " + zip_strerror(za.get()));
    const zip_int64_t index = zip_file_add(za.get(), name.c_str(), source, ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      zip_source_free(source);
      throw Error(file, std::string("cannot add '") + name + "': " + zip_strerror(za.get()));
    }
    const zip_uint64_t idx = static_cast<zip_uint64_t>(index);
    if (zip_set_file_compression(za.get(), idx, compressed ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) != 0) {
      throw Error(file, std::string("cannot set compression: ") + zip_strerror(za.get()));
    }
    // A fixed time stamp (1980-01-02, just after the DOS epoch in any time zone) makes equal arrays give equal files.
    (void)zip_file_set_mtime(za.get(), idx, 315619200, 0);
  }
  if (zip_close(za.get()) != 0) {
    throw Error(file, std::string("cannot write zip archive: ") + zip_strerror(za.get()));
  }
  za.release();  // zip_close freed it
  out.commit();
}

}  // namespace sh::io
