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

(identifier) @local.reference
