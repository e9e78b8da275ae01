#include "array_io.h"

namespace wiiarm::host {

namespace {

nb::object asFloat64(nb::handle obj) {
  static nb::object asarray = nb::module_::import_("numpy").attr("asarray");
  return asarray(obj, "dtype"_a = "float64");
}

}  // namespace

DoubleVec toDoubleVec(nb::handle obj, const char* what, size_t expected) {
  DoubleVec v;
  if (!nb::try_cast(obj, v)) {
    nb::object a;
    try {
      a = asFloat64(obj);
    } catch (nb::python_error&) {
      throw nb::type_error((std::string(what) + ": expected a sequence of numbers").c_str());
    }
    if (!nb::try_cast(a, v))
      throw nb::type_error((std::string(what) + ": expected a 1-D sequence of numbers").c_str());
  }
  if (expected && v.shape(0) != expected)
    throw nb::value_error((std::string(what) + ": expected " + std::to_string(expected) + " values, got " +
                           std::to_string(v.shape(0))).c_str());
  return v;
}

DoubleMat toDoubleMat(nb::handle obj, const char* what, size_t expected_cols) {
  DoubleMat m;
  if (!nb::try_cast(obj, m)) {
    nb::object a;
    try {
      a = asFloat64(obj);
    } catch (nb::python_error&) {
      throw nb::type_error((std::string(what) + ": expected a 2-D array of numbers").c_str());
    }
    if (!nb::try_cast(a, m))
      throw nb::type_error((std::string(what) + ": expected a 2-D array of numbers").c_str());
  }
  if (expected_cols && m.shape(1) != expected_cols)
    throw nb::value_error((std::string(what) + ": expected " + std::to_string(expected_cols) + " columns, got " +
                           std::to_string(m.shape(1))).c_str());
  return m;
}

}  // namespace wiiarm::host
