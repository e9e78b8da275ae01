// numpy in and out for the bindings: arrays the caller passes (any float
// dtype or a plain sequence), and arrays returned to Python that own their
// buffer.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <initializer_list>
#include <string>

namespace wiiarm::host {

namespace nb = nanobind;
using namespace nb::literals;

using DoubleVec = nb::ndarray<const double, nb::ndim<1>, nb::device::cpu>;
using DoubleMat = nb::ndarray<const double, nb::ndim<2>, nb::device::cpu>;

template <typename T>
using NumpyArray = nb::ndarray<nb::numpy, T>;

// An array Python owns (freed with the last reference); zero-filled.
template <typename T>
NumpyArray<T> newArray(std::initializer_list<size_t> shape) {
  size_t n = 1;
  for (size_t s : shape) n *= s;
  T* data = new T[n ? n : 1]();
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
  return NumpyArray<T>(data, shape.size(), shape.begin(), owner);
}

// A new numpy float64 array of `shape` (numpy.empty, filled by the caller
// through data): cheaper per call than exporting a C++ buffer, which is
// what the small per-call results (p, J, q) want.
struct FreshArray {
  nb::object array;
  double* data;
};
FreshArray freshArray(std::initializer_list<size_t> shape);

// A new float64 numpy array of `shape` holding the floats at src (row-major):
// one line per result in the bindings, e.g. joint frames as (n + 1, 4, 4).
nb::object copyOut(const float* src, std::initializer_list<size_t> shape);

// Reads a 1-D sequence of exactly n numbers into out: a numpy array of any
// float or integer dtype (read through the buffer protocol, strides
// respected), a list or tuple, or anything numpy.asarray takes. The fast path
// of every per-call binding: no temporary array is made for numpy input.
void readFloats(nb::handle obj, const char* what, size_t n, float* out);

// A 1-D float64 view of `obj`: a numpy array (converted from another dtype
// if needed) or anything numpy.asarray takes. `what` names the argument in
// the error; expected > 0 checks the length.
DoubleVec toDoubleVec(nb::handle obj, const char* what, size_t expected = 0);
DoubleMat toDoubleMat(nb::handle obj, const char* what, size_t expected_cols = 0);

}  // namespace wiiarm::host
