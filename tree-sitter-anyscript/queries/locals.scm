; Scopes and definitions for AnyScript. AnyScript's lookup is not lexical (a plain name is looked
; up in the current object only, leading dots climb), so these queries serve editors' generic
; "highlight definitions and references" features; the engine does the real name resolution.

(source_file) @local.scope
(body) @local.scope
(class_template_definition) @local.scope

(declaration name: (identifier) @local.definition)
(template_parameter name: (identifier) @local.definition)
(preproc_def name: (identifier) @local.definition)
(preproc_function_def name: (identifier) @local.definition)
(preproc_path name: (identifier) @local.definition)

; Plain names in expressions and assignments refer to objects; members after `.`, argument names
; and declared names do not.
(assignment left: (identifier) @local.reference)
(binary_expression [left: (identifier) right: (identifier)] @local.reference)
(unary_expression operand: (identifier) @local.reference)
(argument_list (identifier) @local.reference)
(array (identifier) @local.reference)
(declaration value: (identifier) @local.reference)
(assignment value: (identifier) @local.reference)
(template_argument value: (identifier) @local.reference)
(member_expression object: (identifier) @local.reference)
(index_expression object: (identifier) @local.reference)
(index_expression index: (identifier) @local.reference)
(call_expression function: (identifier) @local.reference)
(transpose_expression operand: (identifier) @local.reference)
(parenthesized_expression (identifier) @local.reference)
(pointer_expression operand: (identifier) @local.reference)
