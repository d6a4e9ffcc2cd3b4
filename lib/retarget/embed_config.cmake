# cmake -DIN=<json> -DOUT=<cpp> -P embed_config.cmake: the json text as a C++ string constant.
file(READ "${IN}" _text)
# A raw string literal with a delimiter that cannot occur in the json.
string(FIND "${_text}" ")shcfg\"" _clash)
if(NOT _clash EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw-string delimiter )shcfg\"")
endif()
file(WRITE "${OUT}.tmp" "// Generated from ${IN} by embed_config.cmake; edit the json, not this file.\n"
  "namespace sh::retarget::detail {\n"
  "extern const char* const kDefaultConfigJson;\n"
  "const char* const kDefaultConfigJson = R\"shcfg(${_text})shcfg\";\n"
  "}  // namespace sh::retarget::detail\n")
file(RENAME "${OUT}.tmp" "${OUT}")
