// Turns the server's class catalog (`lsp-check --class-catalog`) into VS Code snippets. Kept apart
// from gen-snippets.mjs (which finds and runs lsp-check) so that it is unit tested on a fixture.

/**
 * @typedef {{ name: string, class: string, required: boolean, default: string | null, doc: string | null }} CatalogMember
 * @typedef {{ name: string, base: string | null, doc: string | null, abstract: boolean, members: CatalogMember[] }} CatalogClass
 * @typedef {{ classes: CatalogClass[] }} Catalog
 * @typedef {{ prefix: string, body: string[], description: string, scope?: string }} Snippet
 */

/** Escapes text for a snippet body: `$`, `}` and `\` are snippet syntax. */
export function escapeSnippetText(text) {
  return text.replace(/[\\$}]/g, (c) => "\\" + c);
}

/** A default value on one line (a snippet placeholder cannot hold a newline). */
function oneLine(text) {
  return text.replace(/\s*\n\s*/g, " ").trim();
}

/**
 * The snippet of one concrete class: the declaration with a tab stop for the name, one tab stop
 * per required member (its default, if any, as the placeholder) and the optional members as
 * comments with their defaults, as AnyBody's class templates show them.
 * @param {CatalogClass} cls
 * @returns {Snippet}
 */
export function snippetOfClass(cls) {
  const body = [`${cls.name} \${1:Name} = {`];
  let stop = 2;
  const required = cls.members.filter((m) => m.required);
  const optional = cls.members.filter((m) => !m.required);
  for (const member of required) {
    const placeholder = member.default !== null && member.default !== "" ? oneLine(member.default) : "...";
    body.push(`  ${member.name} = \${${stop}:${escapeSnippetText(placeholder)}};`);
    stop += 1;
  }
  for (const member of optional) {
    const value = member.default !== null && member.default !== "" ? oneLine(member.default) : "";
    body.push(`  //${member.name} = ${escapeSnippetText(value)};`);
  }
  body.push("};$0");
  const base = cls.base ? ` (a ${cls.base})` : "";
  const description = cls.doc ? `${cls.doc}${base}` : `${cls.name}${base}`;
  return { prefix: cls.name, body, description };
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
  const classes = [...catalog.classes].filter((c) => c && typeof c.name === "string" && !c.abstract);
  classes.sort((a, b) => a.name.localeCompare(b.name));
  for (const cls of classes) {
    snippets[cls.name] = snippetOfClass({ ...cls, members: Array.isArray(cls.members) ? cls.members : [] });
  }
  return snippets;
}
