# firn_add_plugin(NAME src...): a contact-law plugin module named firn_NAME.so,
# the file name the plugin loader looks for. Used in-tree and by out-of-tree plugins.
function(firn_add_plugin name)
  add_library(firn_${name} MODULE ${ARGN})
  set_target_properties(firn_${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden)
  target_link_libraries(firn_${name} PRIVATE firn::solver)
  target_compile_features(firn_${name} PRIVATE cxx_std_20)
endfunction()
