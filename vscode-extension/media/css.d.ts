// esbuild bundles the CSS a script imports into a stylesheet next to the script.
declare module "*.css";
