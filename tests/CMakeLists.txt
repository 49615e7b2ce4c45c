# One GoogleTest executable per stage, mirroring src/, and the command's end-to-end tests.
foreach(stage IN LISTS AIMPATH_STAGES ITEMS apps)
  add_subdirectory(${stage})
endforeach()
