; Folding: object bodies, arrays, parameter and argument lists, and multi-line comments.
; `#if` ... `#endif` blocks are not nested in the tree (directives are extras); the language
; server folds them by pairing the directives.

(body) @fold
(array) @fold
(template_parameters) @fold
(template_arguments) @fold
(argument_list) @fold
(comment) @fold
(doc_comment) @fold
