// Exceptions of the core. The Python bindings map each to a Python exception with the same message.
#pragma once

#include <stdexcept>
#include <string>

namespace celbound {

// An argument is malformed: a wrong shape, an index out of range, a non-finite value. Maps to ValueError.
class InvalidArgument : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// The caller's cancel request stopped a render. Maps to celbound.CancelledError.
class Cancelled : public std::runtime_error {
public:
    Cancelled() : std::runtime_error("render cancelled") {}
};

}  // namespace celbound

namespace celbound {

// A render would need more memory than the machine has. Maps to MemoryError.
class OutOfMemory : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace celbound
