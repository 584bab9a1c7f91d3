-- Headless Neovim (0.7+) as a real LSP client of anyscript-lsp. Driven by tests/neovim.rs:
-- the environment names the server, the workspace, the model file and where to write results.
-- Each result is one line `key=value` in RESULT_FILE; the Rust test reads and checks them.

local server = os.getenv("ANYSCRIPT_LSP")
local root = os.getenv("ROOT")
local file = os.getenv("MODEL_FILE")
local out = assert(io.open(os.getenv("RESULT_FILE"), "w"))

local function emit(key, value)
  out:write(key .. "=" .. tostring(value) .. "\n")
  out:flush()
end

local client_id = vim.lsp.start_client({ cmd = { server }, root_dir = root, name = "anyscript" })
emit("client", client_id ~= nil)
vim.cmd("edit " .. file)
local buf = vim.api.nvim_get_current_buf()
vim.lsp.buf_attach_client(buf, client_id)

-- Diagnostics: the fixture has exactly one mistake.
local got = vim.wait(30000, function() return #vim.diagnostic.get(buf) > 0 end, 50)
emit("diagnostics_arrived", got)
local diagnostics = vim.diagnostic.get(buf)
emit("diagnostics_count", #diagnostics)
if diagnostics[1] then
  emit("diagnostic_line", diagnostics[1].lnum)
  emit("diagnostic_code", diagnostics[1].code or (diagnostics[1].user_data and diagnostics[1].user_data.lsp and diagnostics[1].user_data.lsp.code) or "")
end

local client = vim.lsp.get_client_by_id(client_id)
local function position_of(pattern, shift)
  for lnum, line in ipairs(vim.api.nvim_buf_get_lines(buf, 0, -1, false)) do
    local col = line:find(pattern, 1, true)
    if col then return { line = lnum - 1, character = col - 1 + shift } end
  end
end

local uri = vim.uri_from_bufnr(buf)

-- Definition of `ElbowNode` in `..Segs.UpperArm.ElbowNode`.
local at = position_of("..Segs.UpperArm.ElbowNode", 18)
local result = client.request_sync("textDocument/definition", { textDocument = { uri = uri }, position = at }, 20000, buf)
local location = result and result.result
if location and location.range == nil and location[1] then location = location[1] end
emit("definition_line", location and location.range and location.range.start.line or -1)

-- Completion after `..Segs.` (inside the same reference).
local after = position_of("..Segs.UpperArm.ElbowNode", 7)
local completion = client.request_sync("textDocument/completion", { textDocument = { uri = uri }, position = after }, 20000, buf)
local items = completion and completion.result
if items and items.items then items = items.items end
local labels = {}
for _, item in ipairs(items or {}) do table.insert(labels, item.label) end
table.sort(labels)
emit("completion", table.concat(labels, ","))

-- Hover on the segment.
local hover = client.request_sync("textDocument/hover", { textDocument = { uri = uri }, position = position_of("AnySeg UpperArm", 8) }, 20000, buf)
emit("hover", hover and hover.result ~= nil)

-- The code lens row of the study.
local lenses = client.request_sync("textDocument/codeLens", { textDocument = { uri = uri } }, 20000, buf)
local lens_titles = {}
for _, lens in ipairs((lenses and lenses.result) or {}) do
  if lens.command then table.insert(lens_titles, lens.command.title) end
end
emit("code_lenses", table.concat(lens_titles, " | "))

emit("done", true)
out:close()
vim.lsp.stop_client(client_id)
vim.cmd("qall!")
