; Highlighting for AnyScript.
;
; When several patterns capture one node, the LAST one wins (the tree-sitter 0.27 CLI, Neovim
; and Zed all resolve it so): general patterns come first, the specific ones after them.

; General ------------------------------------------------------------------------------------

(identifier) @variable

; Names written in capitals are macros or template parameters by convention (`ON`, `_LEFT_RIGHT_`).
((identifier) @constant
  (#match? @constant "^_*[A-Z][A-Z0-9_]*$"))

((identifier) @constant.builtin
  (#any-of? @constant.builtin "On" "Off" "pi" "x" "y" "z"))

; Operators and punctuation ------------------------------------------------------------------

[
  "=" "??=" "+" "-" "*" "/" "^" "'" "!" "==" "!=" "<" ">" "<=" ">=" "&" "&&" "|" "||"
] @operator

["(" ")" "[" "]" "{" "}"] @punctuation.bracket
[";" "," "."] @punctuation.delimiter

; Literals -----------------------------------------------------------------------------------

(number) @number
(string) @string
(stringify_expression) @string.special
(concatenated_identifier "##" @operator)

; Objects, members and references -------------------------------------------------------------

; `..Segs.UpperArm` (relative to the current scope) and `Main.Model.Segs` refer to other objects.
(path) @variable.reference
(scoped_path) @variable.reference
(scope_dots) @punctuation.delimiter

; Assignments name members of the enclosing object (`Mass = 2;`, `Axes0.x = ...`).
(assignment left: (identifier) @property)
(assignment left: (path) @property)
(var_member left: (identifier) @property)
(var_member left: (path) @property)
(member_expression member: (identifier) @property)
(member_expression member: (path) @property)

(declaration name: (identifier) @variable.definition)
; `AnyFolder &Model = .Model;`: the declared name of a reference.
(declaration reference: "&" name: (identifier) @variable.reference)

; `Main` is the root object.
((identifier) @variable.builtin
  (#eq? @variable.builtin "Main"))

; Classes and templates ----------------------------------------------------------------------

(type_identifier) @type
((type_identifier) @type.builtin
  (#match? @type.builtin "^Any[A-Z]"))

(class_template_definition name: (identifier) @type.definition)
(template_parameter name: (identifier) @variable.parameter)
(template_parameter type: (type_identifier) @type)
(template_argument name: (identifier) @variable.parameter)
; `__CLASS__ = AnyRefNode`: the class of the instances.
(template_parameter
  name: (identifier) @_name
  default: (identifier) @type.builtin
  (#eq? @_name "__CLASS__"))

; Functions and macros -----------------------------------------------------------------------

(call_expression function: (identifier) @function.call)
(call_expression function: (member_expression member: (identifier) @function.method.call))
(call_expression function: (scoped_path) @function.method.call)
(call_expression function: (path) @function.method.call)

((call_expression function: (identifier) @function.builtin)
  (#any-of? @function.builtin
    "abs" "acos" "andfun" "arrcat" "asin" "assert" "atan" "atan2" "ceil" "CompleteNameOf"
    "cos" "cross" "DesignVar" "det" "diag" "eqfun" "error" "expect" "exp" "eye" "farr"
    "FilePathCompleteOf" "flatten" "flattenptr" "floor" "gteqfun" "gtfun" "iarr" "iffun"
    "inv" "linspace" "log" "log10" "lteqfun" "ltfun" "max" "mean" "min" "mod" "neqfun"
    "normalize" "not" "NumElemOf" "Obj2Num" "ObjSearch" "ObjSearchRecursive" "ObjSelect"
    "ObjSort" "orfun" "pow" "repmat" "reshape" "round" "RotMat" "sign" "sin" "SizesOf" "sqrt"
    "strformat" "strquote" "strval" "sum" "take" "tan" "transf3D" "vnorm" "warn" "zeros"))

(macro_call macro: (identifier) @function.macro)
(macro_call macro: (path) @function.macro)
(macro_statement (identifier) @function.macro)

; Placeholders left by the class inserter (`<ObjectName>`): never valid in a model.
(placeholder) @error

; Keywords of the language itself ------------------------------------------------------------

"#class_template" @keyword
(var_modifier) @keyword
(default_value) @keyword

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

(preproc_include path: (string) @string.special)
(preproc_import path: (string) @string.special)
(preproc_arg) @embedded
(preproc_def name: (identifier) @constant.macro)
(preproc_function_def name: (identifier) @function.macro)
(preproc_params (identifier) @variable.parameter)
(preproc_undef name: (identifier) @constant.macro)
(preproc_ifdef name: (identifier) @constant.macro)

; `#path NAME` and `<NAME>` inside strings: path macros.
(preproc_path name: (identifier) @string.special.path)
(preproc_ifpathexists path: (identifier) @string.special.path)
(path_macro) @string.special.path

; Comments ----------------------------------------------------------------------------------

(comment) @comment
(doc_comment) @comment.documentation
