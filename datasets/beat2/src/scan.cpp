// Listing a BEAT2 folder: which clips exist, which files each has, and its split.
#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sh/core/error.h"
#include "sh/core/files.h"
#include "sh/datasets/beat2.h"

namespace sh::datasets {
namespace fs = std::filesystem;
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> fields(1);
  for (char c : line) {
    if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  for (auto& f : fields) f = trim(f);
  return fields;
}

// id -> split from train_test_split.csv. The header must name "id" and "type" columns (in any
// order; a pandas index column before them is tolerated).
std::map<std::string, std::string> read_split_csv(const fs::path& path) {
  std::string text = read_file(path);
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // UTF-8 byte-order mark
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  int id_col = -1, type_col = -1;
  std::map<std::string, std::string> splits;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const std::vector<std::string> f = split_commas(line);
    if (id_col < 0) {
      for (size_t i = 0; i < f.size(); ++i) {
        if (f[i] == "id") id_col = static_cast<int>(i);
        if (f[i] == "type") type_col = static_cast<int>(i);
      }
      if (id_col < 0 || type_col < 0) {
        throw Error(path.string(), "line " + std::to_string(line_no) + ": header is '" + trim(line) +
                                       "', expected 'id,type'");
      }
      continue;
    }
    const size_t need = static_cast<size_t>(std::max(id_col, type_col)) + 1;
    if (f.size() < need || f[id_col].empty()) {
      throw Error(path.string(), "line " + std::to_string(line_no) + ": expected 'id,type', got '" +
                                     trim(line) + "'");
    }
    const std::string& type = f[type_col];
    if (type != "train" && type != "val" && type != "test" && type != "additional") {
      throw Error(path.string(), "line " + std::to_string(line_no) + ": type '" + type +
                                     "' is not train, val, test or additional");
    }
    if (!splits.emplace(f[id_col], type).second) {
      throw Error(path.string(),
                  "line " + std::to_string(line_no) + ": id '" + f[id_col] + "' is listed twice");
    }
  }
  if (id_col < 0) throw Error(path.string(), "empty split file, expected a header 'id,type'");
  return splits;
}

// "2_scott_0_9_9" before "2_scott_0_10_10": runs of digits compare as numbers, so a listing
// follows speaker and sentence order rather than character order.
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      // Compare without leading zeros: longer run is larger, then digit by digit.
      size_t ia = i, jb = j;
      while (ia + 1 < i2 && a[ia] == '0') ++ia;
      while (jb + 1 < j2 && b[jb] == '0') ++jb;
      if (i2 - ia != j2 - jb) return i2 - ia < j2 - jb;
      const int c = a.compare(ia, i2 - ia, b, jb, j2 - jb);
      if (c != 0) return c < 0;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if ((a.size() - i) != (b.size() - j)) return a.size() - i < b.size() - j;
  return a < b;  // equal up to leading zeros: any fixed order
}

enum class Kind { kMotion, kAudio, kTextGrid };

// Adds the files of one kind found in `dir` (not recursive) to the clip table.
void collect(const fs::path& dir, const std::string& ext, Kind kind,
             std::map<std::string, ClipEntry>& clips) {
  if (!fs::is_directory(dir)) return;
  for (const auto& e : fs::directory_iterator(dir)) {
    const fs::path& p = e.path();
    const std::string file = p.filename().string();
    // Hidden names are temporaries (AtomicFile) or editor/OS litter, never data.
    if (file.empty() || file[0] == '.') continue;
    if (lower(p.extension().string()) != ext) continue;
    if (!e.is_regular_file()) continue;
    ClipEntry& c = clips[p.stem().string()];
    switch (kind) {
      case Kind::kMotion: c.motion = p; break;
      case Kind::kAudio: c.audio = p; break;
      case Kind::kTextGrid: c.textgrid = p; break;
    }
  }
}

}  // namespace

Beat2Folder scan_beat2(const fs::path& dir) {
  if (!fs::exists(dir)) throw Error(dir.string(), "folder does not exist");
  if (!fs::is_directory(dir)) throw Error(dir.string(), "not a folder");

  Beat2Folder folder;
  folder.root = dir;
  folder.layout_beat2 = fs::is_directory(dir / "smplxflame_30") || fs::is_directory(dir / "wave16k");

  std::map<std::string, ClipEntry> clips;
  if (folder.layout_beat2) {
    collect(dir / "smplxflame_30", ".npz", Kind::kMotion, clips);
    collect(dir / "wave16k", ".wav", Kind::kAudio, clips);
    collect(dir / "textgrid", ".textgrid", Kind::kTextGrid, clips);
  } else {
    collect(dir, ".npz", Kind::kMotion, clips);
    collect(dir, ".wav", Kind::kAudio, clips);
    collect(dir, ".textgrid", Kind::kTextGrid, clips);
  }

  std::map<std::string, std::string> splits;
  if (fs::is_regular_file(dir / "train_test_split.csv")) {
    folder.split_csv = dir / "train_test_split.csv";
    splits = read_split_csv(folder.split_csv);
  }

  for (auto& [id, clip] : clips) {
    clip.id = id;
    if (auto name = parse_beat2_name(id)) clip.name = *name;
    if (auto it = splits.find(id); it != splits.end()) clip.split = it->second;
    folder.clips.push_back(clip);
  }
  std::sort(folder.clips.begin(), folder.clips.end(),
            [](const ClipEntry& x, const ClipEntry& y) { return natural_less(x.id, y.id); });
  for (const auto& [id, split] : splits) {
    if (!clips.count(id)) folder.listed_without_files.push_back(id);
  }
  return folder;
}

}  // namespace sh::datasets
