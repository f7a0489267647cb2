# Helpers of the scripts that bake provenance into generated headers at build time
# (cmake/build_info.cmake, cmake/physics_code.cmake), included by them.

# OUT_VAR: the first 16 hex digits of the SHA-256 of "<file> <SHA-256 of its content>\n" over
# FILES (paths relative to ROOT, hashed in the order given).
function(nb_files_hash out_var root files)
  set(listing "")
  foreach(f ${files})
    file(SHA256 ${root}/${f} h)
    string(APPEND listing "${f} ${h}\n")
  endforeach()
  string(SHA256 h "${listing}")
  string(SUBSTRING ${h} 0 16 h)
  set(${out_var} ${h} PARENT_SCOPE)
endfunction()

# Writes CONTENT to OUT only when it differs from what OUT holds, so that an unchanged header
# rebuilds nothing.
function(nb_write_if_changed out content)
  file(WRITE ${out}.tmp "${content}")
  execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${out}.tmp ${out})
  file(REMOVE ${out}.tmp)
endfunction()
