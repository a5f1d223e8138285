// A deliberately bad object for the heap gate's self-test: it allocates in every forbidden way
// and throws. Never linked into anything.
#include <cstdlib>
#include <stdexcept>
#include <vector>

int* gate_bad_new() {
  return new int(42);
}
void* gate_bad_malloc() {
  return std::malloc(16);
}
void* gate_bad_calloc() {
  return std::calloc(2, 8);
}
void* gate_bad_realloc(void* p) {
  return std::realloc(p, 32);
}
void gate_bad_throw() {
  throw std::runtime_error("bad");
}
void gate_bad_vector(std::vector<int>& v) {
  v.push_back(1);
}  // std::__throw_length_error
