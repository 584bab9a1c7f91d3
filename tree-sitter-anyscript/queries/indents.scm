; Indentation (nvim-treesitter conventions): bodies, arrays and lists indent their contents.

[
  (body)
  (array)
  (argument_list)
  (template_arguments)
  (template_parameters)
] @indent.begin

["}" ")"] @indent.end @indent.branch

[
  (comment)
  (doc_comment)
  (string)
] @indent.auto
