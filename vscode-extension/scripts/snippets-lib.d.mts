/** Types of snippets-lib.mjs (the build script is plain JavaScript so node runs it as is). */

/** A member of a class in `lsp-check --class-catalog`. */
export interface CatalogMember {
  name: string;
  class: string;
  required: boolean;
  default: string | null;
  doc: string | null;
}

/** A group of object references a class takes (`frames` of a joint), in `lsp-check --class-catalog`. */
export interface CatalogReference {
  name: string;
  class: string;
  min?: number;
  max?: number | null;
  doc?: string | null;
}

/** A class in `lsp-check --class-catalog`. */
export interface CatalogClass {
  name: string;
  base: string | null;
  doc: string | null;
  abstract: boolean;
  /** False for classes a model cannot declare (absent: declarable). */
  declarable?: boolean;
  deprecatedAliasOf?: string | null;
  /** The value kind of a value class (`scalar`, `vec3`, `string`...); null for object classes. */
  value?: string | null;
  members: CatalogMember[];
  references?: CatalogReference[];
}

/** The whole catalog. */
export interface Catalog {
  classes: CatalogClass[];
}

/** A VS Code snippet. */
export interface Snippet {
  prefix: string;
  body: string[];
  description: string;
}

/** Escapes `$` and `\` (and `}` inside a placeholder) for a snippet body. */
export function escapeSnippetText(text: string, inPlaceholder?: boolean): string;
/** The snippet of one concrete class. */
export function snippetOfClass(cls: CatalogClass): Snippet;
/** Every concrete class of the catalog as a snippet, keyed by class name. */
export function snippetsOfCatalog(catalog: Catalog): Record<string, Snippet>;
