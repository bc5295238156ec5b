#pragma once
// The one way the bindings expose an options struct (FitOptions, TrackerOptions, ...): a Python
// class whose attributes are the struct's fields, each bound once with its docstring, and which
// gets from here what every options class has:
//   - a keyword constructor, Options(name=value, ...), that refuses unknown names (TypeError
//     listing the options) and then runs the struct's validate() (facetrack.Error);
//   - validate(), the C++ check (the library runs it again where the options are used);
//   - __repr__ with every field, __eq__, and copy.copy / copy.deepcopy (options are values).
// Enum fields also take their words ("clm+aam", "project-out", ...) where the enum has words
// (facetrack/core/enum_words.hpp), with the library's message for a word it does not know.

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "facetrack/core/enum_words.hpp"

namespace facetrack::python {

namespace py = pybind11;

// Whether EnumWords<Enum> is specialised (the enum has words).
template <typename Enum, typename = void>
struct HasEnumWords : std::false_type {};
template <typename Enum>
struct HasEnumWords<Enum, std::void_t<decltype(EnumWords<Enum>::words)>> : std::true_type {};

// The Python name of a value's type, for messages.
inline std::string type_name(py::handle value) {
  return py::str(py::type::of(value).attr("__name__"));
}

// `value` as a Field; a TypeError naming the option (`qualified`, e.g. "FitOptions.windows") when
// it is not one.
template <typename Field>
Field cast_option(py::handle value, const std::string& qualified) {
  if constexpr (std::is_enum_v<Field> && HasEnumWords<Field>::value) {
    if (py::isinstance<py::str>(value)) return parse_enum<Field>(static_cast<std::string>(py::str(value)));
  }
  // bool is an int in Python: an integer option given True is a mistake, not 1.
  if constexpr (std::is_integral_v<Field> && !std::is_same_v<Field, bool>) {
    if (py::isinstance<py::bool_>(value)) throw py::type_error(qualified + ": expected an integer, got bool");
  }
  try {
    return value.template cast<Field>();
  } catch (const py::cast_error&) {
    throw py::type_error(qualified + ": a " + type_name(value) + " is not a valid value (" +
                         static_cast<std::string>(py::str(value)) + ")");
  }
}

template <typename Options>
class OptionsClass {
 public:
  OptionsClass(py::handle scope, const char* name, const char* doc)
      : class_(scope, name, doc), name_(name), fields_(std::make_shared<Fields>()) {
    auto fields = fields_;
    const std::string class_name = name_;
    class_.def(py::init([fields, class_name](const py::kwargs& kwargs) {
                 Options options;
                 for (const auto& [key, value] : kwargs) {
                   const std::string field = py::cast<std::string>(key);
                   const auto it = fields->setters.find(field);
                   if (it == fields->setters.end())
                     throw py::type_error(class_name + "() has no option '" + field +
                                          "' (its options: " + fields->name_list() + ")");
                   it->second(options, value);
                 }
                 options.validate();
                 return options;
               }),
               "The defaults, with any option given by keyword changed; then validate().");
    class_.def("validate", &Options::validate,
               "Raises facetrack.Error naming the first option out of its range (the classes that take these "
               "options check the same).");
    class_.def("__repr__", [fields, class_name](const Options& options) {
      std::string text = class_name + "(";
      for (std::size_t i = 0; i < fields->order.size(); ++i) {
        const std::string& field = fields->order[i];
        text += (i ? ", " : "") + field + "=" + static_cast<std::string>(py::repr(fields->getters.at(field)(options)));
      }
      return text + ")";
    });
    class_.def("__eq__", [fields](const Options& a, const Options& b) {
      for (const auto& field : fields->order)
        if (!fields->getters.at(field)(a).equal(fields->getters.at(field)(b))) return false;
      return true;
    });
    class_.attr("__hash__") = py::none();  // mutable: not hashable
    class_.def("__copy__", [](const Options& options) { return Options(options); });
    class_.def("__deepcopy__", [](const Options& options, const py::dict&) { return Options(options); });
  }

  // Binds `Options::*member` as the attribute `name`. Nested options structs are returned by
  // reference (options.detection_fit.iterations = 4 changes options); lists and paths are
  // returned as new Python objects (assign a whole list: options.windows = [9, 7, 5]).
  template <typename Field>
  OptionsClass& field(const char* name, Field Options::*member, const char* doc) {
    const std::string qualified = name_ + "." + name;
    auto setter = [member, qualified](Options& options, py::handle value) {
      options.*member = cast_option<Field>(value, qualified);
    };
    fields_->setters.emplace(name, setter);
    fields_->getters.emplace(name, [member](const Options& options) { return py::cast(options.*member); });
    fields_->order.emplace_back(name);
    class_.def_property(name,
                        py::cpp_function([member](Options& options) -> Field& { return options.*member; },
                                         py::return_value_policy::reference_internal),
                        py::cpp_function([setter](Options& options, py::handle value) { setter(options, value); }),
                        doc);
    return *this;
  }

  py::class_<Options>& cls() { return class_; }

 private:
  struct Fields {
    std::map<std::string, std::function<void(Options&, py::handle)>> setters;
    std::map<std::string, std::function<py::object(const Options&)>> getters;
    std::vector<std::string> order;
    std::string name_list() const {
      std::string list;
      for (const auto& field : order) list += (list.empty() ? "" : ", ") + field;
      return list;
    }
  };

  py::class_<Options> class_;
  std::string name_;
  std::shared_ptr<Fields> fields_;
};

}  // namespace facetrack::python
