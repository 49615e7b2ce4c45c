// The io stage in one include: readers and writers for clouds and meshes, formats by
// extension, and the load-time frame transform.
#pragma once

#include "aimpath/io/cloud_io.hpp"
#include "aimpath/io/format.hpp"
#include "aimpath/io/load_transform.hpp"
#include "aimpath/io/mesh_io.hpp"
