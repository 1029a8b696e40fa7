# Function bodies longer than LIMIT lines (awk -v LIMIT=120 -f function_length.awk FILE...), printed
# as "FILE:LINE: NAME is N lines" and counted in the exit status (1 when any). Free functions and
# member functions defined inside a class both count; a lambda counts as part of the function that
# holds it. Strings, character literals and comments are skipped when counting braces.
#
# A block is a function body when the text before its "{" (back to the last ";", "{" or "}") has a
# parameter list and is not a control statement, a class, a namespace or an initialiser.
function header_is_function(h,    t) {
  t = h
  gsub(/^[ \t\n]+|[ \t\n]+$/, "", t)
  if (t !~ /\)/) return 0
  if (t ~ /^(if|for|while|switch|catch|do|else|try)([^A-Za-z0-9_]|$)/) return 0
  if (t ~ /^(namespace|class|struct|union|enum|extern)([^A-Za-z0-9_]|$)/) return 0
  if (t ~ /(^|[^A-Za-z0-9_])(class|struct)[ \t]+[A-Za-z_][A-Za-z0-9_]*[ \t]*(final)?[ \t]*:/) return 0
  if (t ~ /=[ \t]*$/ || t ~ /^[,=(]/ || t ~ /^return([^A-Za-z0-9_]|$)/) return 0
  if (t ~ /\[[^]]*\][ \t]*(\([^)]*\))?[ \t]*(mutable)?[ \t]*(->[^{]*)?$/ && t ~ /=[ \t]*\[/) return 0
  return 1
}
function name_of(h,    t) {
  t = h
  sub(/\(.*/, "", t)
  gsub(/[ \t\n]+$/, "", t)
  n = split(t, w, /[ \t\n*&]+/)
  return w[n]
}
FNR == 1 { depth = 0; in_comment = 0; header = ""; fn_depth = -1; header_line = 0 }
{
  line = $0
  if (line ~ /^[ \t]*#/) next  # preprocessor lines hold no braces that count
  out = ""
  i = 1
  L = length(line)
  while (i <= L) {
    c = substr(line, i, 1)
    two = substr(line, i, 2)
    if (in_comment) {
      if (two == "*/") { in_comment = 0; i += 2; continue }
      i++; continue
    }
    if (two == "//") break
    if (two == "/*") { in_comment = 1; i += 2; continue }
    if (c == "\"" || c == "'") {
      # Raw strings R"(...)" are rare here; ordinary literals end at the first unescaped quote.
      q = c; i++
      while (i <= L) {
        d = substr(line, i, 1)
        if (d == "\\") { i += 2; continue }
        if (d == q) break
        i++
      }
      i++; out = out "s"; continue
    }
    if (c == "{") {
      if (fn_depth < 0 && header_is_function(header)) {
        fn_depth = depth; fn_start = header_line ? header_line : FNR; fn_name = name_of(header)
      }
      depth++; header = ""; header_line = 0; i++; continue
    }
    if (c == "}") {
      depth--
      if (fn_depth >= 0 && depth == fn_depth) {
        n = FNR - fn_start
        if (n > LIMIT) { printf "%s:%d: %s is %d lines (at most %d)\n", FILENAME, fn_start, fn_name, n, LIMIT; found++ }
        fn_depth = -1
      }
      header = ""; header_line = 0; i++; continue
    }
    if (c == ";") { header = ""; header_line = 0; i++; continue }
    if (header_line == 0 && c !~ /[ \t]/) header_line = FNR
    header = header c
    i++
  }
  header = header " "
}
END { exit found ? 1 : 0 }
