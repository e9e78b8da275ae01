#include "array_io.h"

#include <cstring>

namespace wiiarm::host {

namespace {

nb::object asFloat64(nb::handle obj) {
  static nb::object asarray = nb::module_::import_("numpy").attr("asarray");
  return asarray(obj, "dtype"_a = "float64");
}

[[noreturn]] void wrongLength(const char* what, size_t expected, size_t got) {
  throw nb::value_error((std::string(what) + ": expected " + std::to_string(expected) + " values, got " +
                         std::to_string(got)).c_str());
}

// One element of a buffer in its struct-module format ("d", "<f", "q", ...).
bool readElement(const char* fmt, const char* p, double& v) {
  while (*fmt == '<' || *fmt == '=' || *fmt == '@' || *fmt == '!' || *fmt == '>') ++fmt;
  if (fmt[0] == '\0' || fmt[1] != '\0') return false;
  switch (fmt[0]) {
    case 'd': { double x; std::memcpy(&x, p, sizeof x); v = x; return true; }
    case 'f': { float x; std::memcpy(&x, p, sizeof x); v = x; return true; }
    case 'b': v = *reinterpret_cast<const signed char*>(p); return true;
    case 'B': v = *reinterpret_cast<const unsigned char*>(p); return true;
    case '?': v = *p ? 1.0 : 0.0; return true;
    case 'h': { int16_t x; std::memcpy(&x, p, sizeof x); v = x; return true; }
    case 'H': { uint16_t x; std::memcpy(&x, p, sizeof x); v = x; return true; }
    case 'i': { int32_t x; std::memcpy(&x, p, sizeof x); v = x; return true; }
    case 'I': { uint32_t x; std::memcpy(&x, p, sizeof x); v = x; return true; }
    case 'l': case 'q': { int64_t x; std::memcpy(&x, p, sizeof x); v = double(x); return true; }
    case 'L': case 'Q': { uint64_t x; std::memcpy(&x, p, sizeof x); v = double(x); return true; }
    default: return false;
  }
}

// Through the buffer protocol; false when obj has none or an unusual layout.
bool readBuffer(PyObject* obj, const char* what, size_t n, float* out) {
  if (!PyObject_CheckBuffer(obj)) return false;
  Py_buffer view;
  if (PyObject_GetBuffer(obj, &view, PyBUF_RECORDS_RO) != 0) {
    PyErr_Clear();
    return false;
  }
  bool ok = view.ndim == 1 && view.format != nullptr;
  if (ok && size_t(view.shape[0]) != n) {
    const size_t got = size_t(view.shape[0]);
    PyBuffer_Release(&view);
    wrongLength(what, n, got);
  }
  for (size_t i = 0; ok && i < n; ++i) {
    double v = 0;
    ok = readElement(view.format, static_cast<const char*>(view.buf) + i * view.strides[0], v);
    out[i] = float(v);
  }
  PyBuffer_Release(&view);
  return ok;
}

}  // namespace

FreshArray freshArray(std::initializer_list<size_t> shape) {
  static nb::object empty = nb::module_::import_("numpy").attr("empty");
  PyObject* dims = PyTuple_New(Py_ssize_t(shape.size()));
  if (!dims) throw nb::python_error();
  Py_ssize_t i = 0;
  for (size_t d : shape) PyTuple_SET_ITEM(dims, i++, PyLong_FromSize_t(d));
  nb::object arr = empty(nb::steal(dims));
  Py_buffer view;
  if (PyObject_GetBuffer(arr.ptr(), &view, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) != 0) throw nb::python_error();
  double* data = static_cast<double*>(view.buf);
  PyBuffer_Release(&view);  // the array owns the memory; it outlives the view
  return {arr, data};
}

nb::object copyOut(const float* src, std::initializer_list<size_t> shape) {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  FreshArray out = freshArray(shape);
  for (size_t i = 0; i < n; ++i) out.data[i] = src[i];
  return out.array;
}

void readFloats(nb::handle obj, const char* what, size_t n, float* out) {
  if (readBuffer(obj.ptr(), what, n, out)) return;
  if (PyList_Check(obj.ptr()) || PyTuple_Check(obj.ptr())) {
    const size_t got = size_t(PySequence_Fast_GET_SIZE(obj.ptr()));
    if (got != n) wrongLength(what, n, got);
    PyObject** items = PySequence_Fast_ITEMS(obj.ptr());
    bool ok = true;
    for (size_t i = 0; ok && i < n; ++i) {
      const double v = PyFloat_AsDouble(items[i]);
      ok = !(v == -1.0 && PyErr_Occurred());
      out[i] = float(v);
    }
    if (ok) return;
    PyErr_Clear();
  }
  const DoubleVec v = toDoubleVec(obj, what, n);  // numpy.asarray and its errors
  for (size_t i = 0; i < n; ++i) out[i] = float(v.view()(i));
}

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
  if (expected && v.shape(0) != expected) wrongLength(what, expected, v.shape(0));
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
