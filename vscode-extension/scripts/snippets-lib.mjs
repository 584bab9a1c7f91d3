// Turns the server's class catalog (`lsp-check --class-catalog`) into VS Code snippets. Kept apart
// from gen-snippets.mjs (which finds and runs lsp-check) so that it is unit tested on a fixture.

/**
 * @typedef {{ name: string, class: string, required: boolean, default: string | null, doc: string | null }} CatalogMember
 * @typedef {{ name: string, class: string, min?: number, max?: number | null, doc?: string | null }} CatalogReference
 * @typedef {{ name: string, base: string | null, doc: string | null, abstract: boolean, declarable?: boolean,
 *   deprecatedAliasOf?: string | null, value?: string | null, members: CatalogMember[], references?: CatalogReference[] }} CatalogClass
 * @typedef {{ classes: CatalogClass[] }} Catalog
 * @typedef {{ prefix: string, body: string[], description: string, scope?: string }} Snippet
 */

/**
 * Escapes text for a snippet body: `$` and `\` are snippet syntax everywhere, `}` only inside a
 * placeholder (where it would end it).
 */
export function escapeSnippetText(text, inPlaceholder = true) {
  return text.replace(inPlaceholder ? /[\\$}]/g : /[\\$]/g, (c) => "\\" + c);
}

/** A default value on one line (a snippet placeholder cannot hold a newline). */
function oneLine(text) {
  return text.replace(/\s*\n\s*/g, " ").trim();
}

/** The placeholder of a value class's snippet (`AnyVar x = 0;`), by the catalog's value kind. */
const VALUE_PLACEHOLDERS = {
  scalar: "0",
  int: "0",
  vec3: "{0, 0, 0}",
  vec4: "{0, 0, 0, 0}",
  mat33: "{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}",
  vector: "{0}",
  matrix: "{{0}}",
  int_array: "{0}",
  string: '""',
  string_array: '{""}',
  switch: "On",
  pointer: "&.Object",
  pointer_array: "{&.Object}",
};

/** How many reference lines a group gets: its minimum, at most three (the rest are the user's). */
const MAX_REFERENCE_LINES = 3;

/**
 * The snippet of one concrete class: the declaration with a tab stop for the name, then
 * - for a value class (`value` in the catalog: AnyVar, AnyString...), the value as a tab stop;
 * - otherwise one reference line per required reference (`AnyRefFrame &${n:Frame1} = ${m:...};`),
 *   one tab stop per required member (its default, if any, as the placeholder) and the optional
 *   members as comments with their defaults, as AnyBody's class templates show them.
 * @param {CatalogClass} cls
 * @returns {Snippet}
 */
export function snippetOfClass(cls) {
  const base = cls.base ? ` (base: ${cls.base})` : "";
  const description = cls.doc ? `${cls.doc}${base}` : `${cls.name}${base}`;
  if (typeof cls.value === "string") {
    const placeholder = VALUE_PLACEHOLDERS[cls.value] ?? "...";
    return { prefix: cls.name, body: [`${cls.name} \${1:Name} = \${2:${escapeSnippetText(placeholder)}};$0`], description };
  }
  const body = [`${cls.name} \${1:Name} = {`];
  let stop = 2;
  // A group inherited along two paths may be listed twice; one set of lines is enough.
  const seen = new Set();
  for (const group of Array.isArray(cls.references) ? cls.references : []) {
    if (seen.has(group.name)) {
      continue;
    }
    seen.add(group.name);
    const count = Math.min(Math.max(0, group.min ?? 0), MAX_REFERENCE_LINES);
    const stem = referenceStem(group.name);
    for (let i = 1; i <= count; i += 1) {
      body.push(`  ${group.class} &\${${stop}:${stem}${count > 1 ? i : ""}} = \${${stop + 1}:...};`);
      stop += 2;
    }
  }
  const members = Array.isArray(cls.members) ? cls.members : [];
  for (const member of members.filter((m) => m.required)) {
    const placeholder = member.default !== null && member.default !== "" ? oneLine(member.default) : "...";
    body.push(`  ${member.name} = \${${stop}:${escapeSnippetText(placeholder)}};`);
    stop += 1;
  }
  for (const member of members.filter((m) => !m.required)) {
    const value = member.default !== null && member.default !== "" ? oneLine(member.default) : "";
    body.push(`  //${member.name} = ${escapeSnippetText(value, false)};`);
  }
  body.push("};$0");
  return { prefix: cls.name, body, description };
}

/** `frames` → `Frame`, `measures` → `Measure`, `point` → `Point`: the name stem of reference lines. */
function referenceStem(group) {
  const singular = group.endsWith("s") && group.length > 1 ? group.slice(0, -1) : group;
  return singular.charAt(0).toUpperCase() + singular.slice(1);
}

/**
 * Every concrete class of the catalog as a snippet, keyed and sorted by class name.
 * @param {Catalog} catalog
 * @returns {Record<string, Snippet>}
 */
export function snippetsOfCatalog(catalog) {
  if (!catalog || !Array.isArray(catalog.classes)) {
    throw new Error('the class catalog has no "classes" array');
  }
  /** @type {Record<string, Snippet>} */
  const snippets = {};
  // Abstract classes, classes a model cannot declare and deprecated aliases get no snippet: a
  // snippet is an invitation to write that class.
  const classes = [...catalog.classes].filter(
    (c) => c && typeof c.name === "string" && !c.abstract && c.declarable !== false && !c.deprecatedAliasOf,
  );
  classes.sort((a, b) => a.name.localeCompare(b.name));
  for (const cls of classes) {
    snippets[cls.name] = snippetOfClass({ ...cls, members: Array.isArray(cls.members) ? cls.members : [] });
  }
  return snippets;
}
