#include "gdal_env.hpp"

#include <cpl_error.h>
#include <gdal.h>

#include <mutex>

namespace rainflood::gis {

void ensure_gdal() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetErrorHandler(CPLQuietErrorHandler);
  });
}

std::string last_gdal_error() {
  const char* msg = CPLGetLastErrorMsg();
  return (msg && *msg) ? std::string(msg) : std::string("no detail from GDAL");
}

void reset_gdal_error() { CPLErrorReset(); }

}  // namespace rainflood::gis
