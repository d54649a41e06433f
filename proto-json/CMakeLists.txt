add_library(sigmad_proto
  src/dataset_json.cpp
  src/dispatcher.cpp
  src/factor_json.cpp
  src/framing.cpp
  src/json_limits.cpp
  src/json_text.cpp
  src/messages.cpp
  src/model_json.cpp
  src/parse_error_reason.cpp
  src/rpc_error.cpp
  src/update_frame.cpp
)
add_library(sigmad::proto ALIAS sigmad_proto)
target_include_directories(sigmad_proto
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
target_link_libraries(sigmad_proto
  PUBLIC sigmad::core nlohmann_json::nlohmann_json
  PRIVATE sigmad_warnings)
target_compile_features(sigmad_proto PUBLIC cxx_std_20)
