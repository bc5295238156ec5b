# The ctest fixture gltf_validator_setup: installs the Khronos glTF validator (the npm package
# gltf-validator, pinned) into DIR with the machine's npm, from the npm registry only. Without
# node or npm it warns and succeeds, and test_gltf_export then skips its validation with a WARN.
#   cmake -DDIR=<build>/tools/gltf-validator -P cmake/InstallGltfValidator.cmake
set(version 2.0.0-dev.3.10)
if(EXISTS "${DIR}/node_modules/gltf-validator/package.json")
  file(READ "${DIR}/node_modules/gltf-validator/package.json" manifest)
  if(manifest MATCHES "\"version\": *\"${version}\"")
    message(STATUS "gltf-validator ${version} already in ${DIR}")
    return()
  endif()
endif()
find_program(NPM npm)
find_program(NODE node)
if(NOT NPM OR NOT NODE)
  message(WARNING "WARN: node/npm not found: the glTF files will not be checked by the Khronos validator")
  return()
endif()
file(MAKE_DIRECTORY "${DIR}")
execute_process(COMMAND "${NPM}" install --no-audit --no-fund --no-save --prefix "${DIR}" "gltf-validator@${version}"
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output TIMEOUT 300)
if(NOT result EQUAL 0)
  message(WARNING "WARN: npm could not install gltf-validator@${version} (${result}): ${output}")
  return()
endif()
message(STATUS "gltf-validator ${version} installed in ${DIR}")
