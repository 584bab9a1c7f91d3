; Tags (symbols) for AnyScript: objects, class templates and macros.

(class_template_definition
  name: (identifier) @name) @definition.class

(declaration
  name: (identifier) @name
  value: (body)) @definition.module

(declaration
  name: (identifier) @name) @definition.constant

(preproc_def
  name: (identifier) @name) @definition.macro

(preproc_function_def
  name: (identifier) @name) @definition.macro

(preproc_path
  name: (identifier) @name) @definition.macro

(macro_call
  macro: (identifier) @name) @reference.call

(call_expression
  function: (identifier) @name) @reference.call

(declaration
  type: (type_identifier) @name) @reference.class
