// Starts `cegis lsp` (over stdio) for .scn and .mtl files and stops it with the editor.
"use strict";

const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

async function activate(context) {
  const settings = vscode.workspace.getConfiguration("cegis.server");
  const server = {
    command: settings.get("command", "cegis"),
    args: settings.get("args", ["lsp"]),
  };
  client = new LanguageClient(
    "cegis",
    "cegis language server",
    { run: server, debug: server },
    {
      documentSelector: [
        { scheme: "file", language: "scn" },
        { scheme: "file", language: "mtl" },
        { scheme: "untitled", language: "scn" },
        { scheme: "untitled", language: "mtl" },
      ],
      // .mtl files changed on disk re-check the open scenarios that import them.
      synchronize: { fileEvents: vscode.workspace.createFileSystemWatcher("**/*.mtl") },
    }
  );
  context.subscriptions.push(
    vscode.commands.registerCommand("cegis.restartServer", () => client.restart())
  );
  await client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
