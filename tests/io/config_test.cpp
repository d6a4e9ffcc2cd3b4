// Configs: YAML and JSON reading, typed scalars, errors with lines, overrides, merge order.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "io_test_util.h"
#include "sh/io/config.h"

namespace sh::io {
namespace {

using nlohmann::json;

std::filesystem::path write_text(const std::string& dir_name, const std::string& file, const std::string& text) {
  const auto dir = sh::testing::temp_dir(dir_name);
  test::write_bytes(dir / file, text);
  return dir / file;
}

TEST(IoConfig, YamlScalarsAreTyped) {
  const auto path = write_text("config_yaml_types", "c.yaml",
                               "int: 42\n"
                               "negative: -7\n"
                               "hex: 0x1F\n"
                               "octal: 0o17\n"
                               "float: 1.5\n"
                               "exp: 1e-5\n"
                               "inf: .inf\n"
                               "ninf: -.inf\n"
                               "nan: .nan\n"
                               "yes_bool: true\n"
                               "no_bool: False\n"
                               "tilde: ~\n"
                               "null_word: null\n"
                               "empty:\n"
                               "text: hello world\n"
                               "quoted_int: \"42\"\n"
                               "quoted_bool: 'true'\n"
                               "yes_word: yes\n"
                               "version: 1.2.3\n"
                               "tagged_str: !!str 17\n"
                               "tagged_float: !!float 3\n"
                               "block: |\n"
                               "  line one\n"
                               "  line two\n");
  const json c = read_config(path);
  EXPECT_TRUE(c["int"].is_number_integer());
  EXPECT_EQ(c["int"].get<int>(), 42);
  EXPECT_EQ(c["negative"].get<int>(), -7);
  EXPECT_EQ(c["hex"].get<int>(), 31);
  EXPECT_EQ(c["octal"].get<int>(), 15);
  EXPECT_TRUE(c["float"].is_number_float());
  EXPECT_EQ(c["float"].get<double>(), 1.5);
  EXPECT_TRUE(c["exp"].is_number_float());
  EXPECT_EQ(c["exp"].get<double>(), 1e-5);
  EXPECT_TRUE(std::isinf(c["inf"].get<double>()) && c["inf"].get<double>() > 0);
  EXPECT_TRUE(std::isinf(c["ninf"].get<double>()) && c["ninf"].get<double>() < 0);
  EXPECT_TRUE(std::isnan(c["nan"].get<double>()));
  EXPECT_EQ(c["yes_bool"], true);
  EXPECT_EQ(c["no_bool"], false);
  EXPECT_TRUE(c["tilde"].is_null());
  EXPECT_TRUE(c["null_word"].is_null());
  EXPECT_TRUE(c["empty"].is_null());
  EXPECT_EQ(c["text"], "hello world");
  EXPECT_EQ(c["quoted_int"], "42");
  EXPECT_EQ(c["quoted_bool"], "true");
  EXPECT_EQ(c["yes_word"], "yes");  // YAML 1.2: only true/false are booleans
  EXPECT_EQ(c["version"], "1.2.3");
  EXPECT_EQ(c["tagged_str"], "17");
  EXPECT_TRUE(c["tagged_float"].is_number_float());
  EXPECT_EQ(c["tagged_float"].get<double>(), 3.0);
  EXPECT_EQ(c["block"], "line one\nline two\n");
}

TEST(IoConfig, YamlNestingListsAndAliases) {
  const auto path = write_text("config_yaml_nesting", "c.yml",
                               "train:\n"
                               "  lr: 2.0e-4\n"
                               "  steps: [100, 200]\n"
                               "  parts:\n"
                               "    - upper\n"
                               "    - {name: hands, dims: 180}\n"
                               "base: &b {x: 1}\n"
                               "copy: *b\n");
  const json c = read_config(path);
  EXPECT_EQ(c["train"]["lr"].get<double>(), 2.0e-4);
  EXPECT_EQ(c["train"]["steps"], json::array({100, 200}));
  EXPECT_EQ(c["train"]["parts"][0], "upper");
  EXPECT_EQ(c["train"]["parts"][1]["dims"], 180);
  EXPECT_EQ(c["copy"]["x"], 1);
}

TEST(IoConfig, JsonParses) {
  const auto path = write_text("config_json", "c.json", R"({"a": {"b": [1, 2.5, "x", null, true]}, "n": -3})");
  const json c = read_config(path);
  EXPECT_EQ(c["a"]["b"][1].get<double>(), 2.5);
  EXPECT_EQ(c["n"], -3);
  EXPECT_TRUE(c["a"]["b"][3].is_null());
}

TEST(IoConfig, EmptyFileSetsNothing) {
  EXPECT_EQ(read_config(write_text("config_empty", "c.yaml", "# only a comment\n")), json::object());
}

TEST(IoConfig, YamlSyntaxErrorNamesFileAndLine) {
  const auto path = write_text("config_yaml_error", "bad.yaml",
                               "a: 1\n"
                               "b: [1, 2\n"
                               "c: 3\n"
                               "d: {\n");
  try {
    read_config(path);
    FAIL() << "no error";
  } catch (const sh::Error& e) {
    EXPECT_EQ(e.path(), path.string());
    EXPECT_NE(std::string(e.what()).find("line "), std::string::npos) << e.what();
  }
  const auto tab = write_text("config_yaml_error2", "bad.yaml",
                              "a: 1\n"
                              "b:\n"
                              "  c: 2\n"
                              " d: 3\n");
  EXPECT_SH_ERROR(read_config(tab), tab.string() + ": line 4: ");
}

TEST(IoConfig, YamlDuplicateKeyNamesTheLine) {
  const auto path = write_text("config_yaml_dup", "dup.yaml", "a: 1\nb: 2\na: 3\n");
  EXPECT_SH_ERROR(read_config(path), path.string() + ": line 3: duplicate key 'a'");
}

TEST(IoConfig, JsonSyntaxErrorNamesFileAndLine) {
  const auto path = write_text("config_json_error", "bad.json",
                               "{\n"
                               "  \"a\": 1,\n"
                               "  \"b\": [1, 2,],\n"
                               "  \"c\": 3\n"
                               "}\n");
  EXPECT_SH_ERROR(read_config(path), path.string() + ": line 3, column ");
  const auto truncated = write_text("config_json_error2", "t.json", "{\n  \"a\": {\n    \"b\": 1\n");
  EXPECT_SH_ERROR(read_config(truncated), truncated.string() + ": line 4");
}

TEST(IoConfig, TopLevelMustBeAMapping) {
  EXPECT_SH_ERROR(read_config(write_text("config_list", "l.yaml", "- 1\n- 2\n")), "l.yaml: top level is a list");
  EXPECT_SH_ERROR(read_config(write_text("config_scalar", "s.json", "42")), "s.json: top level is a single value");
}

TEST(IoConfig, MissingFileIsAnError) {
  const auto dir = sh::testing::temp_dir("config_missing");
  EXPECT_SH_ERROR(read_config(dir / "none.yaml"), (dir / "none.yaml").string() + ": ");
}

TEST(IoConfig, OverridesSetTypedValues) {
  json c = {{"a", {{"b", 1}}}, {"list", {1, 2, 3}}};
  apply_override(c, "a.b=3");
  EXPECT_EQ(c["a"]["b"], 3);
  apply_override(c, "a.c=hello");
  EXPECT_EQ(c["a"]["c"], "hello");
  apply_override(c, "a.d=[1, 2]");
  EXPECT_EQ(c["a"]["d"], json::array({1, 2}));
  apply_override(c, "x.y.z=true");
  EXPECT_EQ(c["x"]["y"]["z"], true);
  apply_override(c, "lr=1e-4");
  EXPECT_EQ(c["lr"].get<double>(), 1e-4);
  apply_override(c, "path=/data/a=b.wav");  // only the first '=' splits
  EXPECT_EQ(c["path"], "/data/a=b.wav");
  apply_override(c, "list.1=20");
  EXPECT_EQ(c["list"], json::array({1, 20, 3}));
  apply_override(c, "nothing=null");
  EXPECT_TRUE(c["nothing"].is_null());
  apply_override(c, "quoted=\"42\"");
  EXPECT_EQ(c["quoted"], "42");
  apply_override(c, "blank=");
  EXPECT_EQ(c["blank"], "");
  apply_overrides(c, {"m.n=1", "m.o=2"});
  EXPECT_EQ(c["m"], json({{"n", 1}, {"o", 2}}));
}

TEST(IoConfig, MalformedOverridesThrow) {
  json c = {{"a", {{"b", 1}}}, {"list", {1, 2}}};
  const json before = c;
  EXPECT_THROW(apply_override(c, "no_equals_sign"), std::invalid_argument);
  EXPECT_THROW(apply_override(c, "=3"), std::invalid_argument);
  EXPECT_THROW(apply_override(c, "a..b=3"), std::invalid_argument);
  EXPECT_THROW(apply_override(c, "a.=3"), std::invalid_argument);
  EXPECT_THROW(apply_override(c, "a.b.c=3"), std::invalid_argument);  // a.b is a number
  EXPECT_THROW(apply_override(c, "list.5=3"), std::invalid_argument);
  EXPECT_EQ(c, before);
}

TEST(IoConfig, ResolveOrderIsDefaultsThenFileThenOverrides) {
  const auto path = write_text("config_resolve", "job.yaml",
                               "b:\n"
                               "  c: 20\n"
                               "list: [9]\n"
                               "e: 5\n"
                               "a: 50\n");
  const json defaults = {{"a", 1}, {"b", {{"c", 2}, {"d", 3}}}, {"list", {1, 2}}, {"f", "keep"}};
  const json c = resolve_config(defaults, path, {"b.d=30", "a=100"});
  EXPECT_EQ(c["a"], 100);                   // override beats file beats default
  EXPECT_EQ(c["b"]["c"], 20);               // file beats default, inside a merged object
  EXPECT_EQ(c["b"]["d"], 30);               // override of a default the file kept
  EXPECT_EQ(c["list"], json::array({9}));   // lists are replaced, not merged
  EXPECT_EQ(c["e"], 5);
  EXPECT_EQ(c["f"], "keep");
  // No file: defaults and overrides only.
  const json d = resolve_config(defaults, {}, {"f=changed"});
  EXPECT_EQ(d["f"], "changed");
  EXPECT_EQ(d["b"]["c"], 2);
}

TEST(IoConfig, WriteJsonIsAtomicAndReadsBack) {
  const auto dir = sh::testing::temp_dir("config_write");
  const json value = {{"name", "run 1"}, {"lr", 2e-4}, {"steps", {1, 2, 3}}, {"nested", {{"ok", true}}}};
  write_json(dir / "out" / "resolved.json", value);
  const std::string text = test::read_bytes(dir / "out" / "resolved.json");
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_NE(text.find("\n  \"lr\""), std::string::npos);  // pretty, 2-space indent
  EXPECT_EQ(read_config(dir / "out" / "resolved.json"), value);
  EXPECT_EQ(sh::testing::list_files(dir).size(), 1u);
}

}  // namespace
}  // namespace sh::io
