"""The language server of `cegis lsp`: the diagnostics of `cegis lint` and more, as one types.

`positions` converts between our 1-based code-point positions and LSP's 0-based ones, `features`
answers each request from an Analysis (pure functions), `server` holds the open documents and
speaks the protocol (pygls 2.x), `stdio` guards its input and output streams.
"""
