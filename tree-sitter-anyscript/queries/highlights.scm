; Highlighting for AnyScript. The first pattern that captures a node wins (tree-sitter-highlight),
; so the specific patterns come before the general ones.

; Comments ----------------------------------------------------------------------------------

(doc_comment) @comment.documentation
(comment) @comment

; Directives ---------------------------------------------------------------------------------

[
  "#include"
  "#import"
  "#path"
  "#define"
  "#undef"
  "#if"
  "#ifdef"
  "#ifndef"
  "#ifpathexists"
  "#ifnpathexists"
] @keyword.directive

(preproc_else) @keyword.directive
(preproc_endif) @keyword.directive
(preproc_directive) @keyword.directive

; `#path NAME` and `<NAME>` inside strings: path macros.
(preproc_path name: (identifier) @string.special.path)
(path_macro) @string.special.path
(preproc_ifpathexists path: (identifier) @string.special.path)

(preproc_def name: (identifier) @constant.macro)
(preproc_function_def name: (identifier) @function.macro)
(preproc_params (identifier) @variable.parameter)
(preproc_undef name: (identifier) @constant.macro)
(preproc_ifdef name: (identifier) @constant.macro)
(preproc_arg) @embedded
(preproc_include path: (string) @string.special)
(preproc_import path: (string) @string.special)

; Keywords of the language itself ------------------------------------------------------------

[
  "#class_template"


] @keyword

(var_modifier) @keyword
(default_value) @keyword

; Classes and templates ----------------------------------------------------------------------

(class_template_definition name: (identifier) @type.definition)
(template_parameter type: (type_identifier) @type)
(template_parameter name: (identifier) @variable.parameter)
(template_argument name: (identifier) @variable.parameter)

((type_identifier) @type.builtin
  (#match? @type.builtin "^Any[A-Z]"))
(type_identifier) @type

; Placeholders left by the class inserter (`<ObjectName>`): never valid in a model.
(placeholder) @error

; Objects, members and references -------------------------------------------------------------

; `AnyFolder &Model = .Model;`: the declared name of a reference.
(declaration reference: "&" name: (identifier) @variable.reference)
(declaration name: (identifier) @variable.definition)

; `Main` is the root object.
((identifier) @variable.builtin
  (#eq? @variable.builtin "Main"))

; Assignments name members of the enclosing object (`Mass = 2;`, `Axes0.x = ...`).
(assignment left: (identifier) @property)
(assignment left: (path) @property)
(var_member left: (path) @property)
(var_member left: (identifier) @property)
(member_expression member: (identifier) @property)

; `..Segs.UpperArm` (relative to the current scope) and `Main.Model.Segs` refer to other objects.
(scoped_path) @variable.reference
(path) @variable.reference

; Functions and macros -----------------------------------------------------------------------

(macro_call macro: (identifier) @function.macro)
(macro_call macro: (path) @function.macro)
(macro_statement (identifier) @function.macro)

((call_expression function: (identifier) @function.builtin)
  (#any-of? @function.builtin
    "abs" "acos" "andfun" "arrcat" "asin" "assert" "atan" "atan2" "ceil" "CompleteNameOf"
    "cos" "cross" "DesignVar" "det" "diag" "eqfun" "error" "expect" "exp" "eye" "farr"
    "FilePathCompleteOf" "flatten" "flattenptr" "floor" "gteqfun" "gtfun" "iarr" "iffun"
    "inv" "linspace" "log" "log10" "lteqfun" "ltfun" "max" "mean" "min" "mod" "neqfun"
    "normalize" "not" "NumElemOf" "Obj2Num" "ObjSearch" "ObjSearchRecursive" "ObjSelect"
    "ObjSort" "orfun" "pow" "repmat" "reshape" "round" "RotMat" "sign" "sin" "SizesOf" "sqrt"
    "strformat" "strquote" "strval" "sum" "take" "tan" "transf3D" "vnorm" "warn" "zeros"))
(call_expression function: (identifier) @function.call)
(call_expression function: (member_expression member: (identifier) @function.method.call))
(call_expression function: (scoped_path) @function.method.call)
(call_expression function: (path) @function.method.call)

; Constants ----------------------------------------------------------------------------------

((identifier) @constant.builtin
  (#any-of? @constant.builtin "On" "Off" "pi" "x" "y" "z"))

; Names written in capitals are macros or template parameters by convention (`ON`, `_LEFT_RIGHT_`).
((identifier) @constant
  (#match? @constant "^_*[A-Z][A-Z0-9_]*$"))

(stringify_expression) @string.special
(concatenated_identifier "##" @operator)

; Literals -----------------------------------------------------------------------------------

(number) @number
(string) @string

; Operators and punctuation ------------------------------------------------------------------

[
  "=" "??=" "+" "-" "*" "/" "^" "'" "!" "==" "!=" "<" ">" "<=" ">=" "&" "&&" "|" "||"
] @operator

["(" ")" "[" "]" "{" "}"] @punctuation.bracket
[";" "," "."] @punctuation.delimiter

(identifier) @variable
