function st = run_experiment(base_url, experiment, token)
% RUN_EXPERIMENT  Runs a FlexLab experiment on a server and prints its step figures.
%
%   st = run_experiment()                 fig3_2_lqr_step on http://127.0.0.1:8080
%   st = run_experiment(base_url, experiment)
%   st = run_experiment(base_url, experiment, token)
%
%   base_url    the server (flexlab serve), default 'http://127.0.0.1:8080'
%   experiment  a preset's name (GET /api/experiments lists them; its JSON comes
%               from GET /api/experiments/{name}) or an experiment JSON file;
%               default 'fig3_2_lqr_step'
%   token       the server's access token when it needs one (bound off
%               loopback, or --token); default getenv('FLEXLAB_TOKEN')
%
%   Posts the experiment to POST /api/runs, polls GET /api/runs/{id} until it is
%   done, prints each run's step figures (rise and settling time [s], overshoot
%   [%], final error [deg], torque range [N.m]) and reads the first run's samples
%   (GET /api/runs/{id}?format=csv&run=<label>). Returns the run's status (a
%   struct: id, state, name, runs, summary).
%
%   Works in MATLAB (R2016b or later: webread, webwrite, jsondecode) and GNU
%   Octave 7 or later. Octave's webwrite sends only form-encoded name=value
%   pairs, not a JSON body, so under Octave the one POST goes through curl.

  if nargin < 1 || isempty(base_url)
    base_url = 'http://127.0.0.1:8080';
  end
  if nargin < 2 || isempty(experiment)
    experiment = 'fig3_2_lqr_step';
  end
  if nargin < 3
    token = getenv('FLEXLAB_TOKEN');
  end
  base_url = regexprep(base_url, '/+$', '');

  if exist(experiment, 'file') == 2
    body = fileread(experiment);
  else
    body = get_text([base_url '/api/experiments/' experiment], token);
  end
  queued = jsondecode(post_json([base_url '/api/runs'], body, token));
  fprintf('%s queued: %s\n', queued.id, experiment);

  % Poll until the run is done (fig3_2_lqr_step: about half a second).
  t0 = tic;
  while true
    st = jsondecode(get_text([base_url '/api/runs/' queued.id], token));
    if strcmp(st.state, 'done')
      break;
    elseif strcmp(st.state, 'failed')
      error('run_experiment: %s failed: %s', st.id, st.error);
    elseif toc(t0) > 300
      error('run_experiment: %s is still %s after 300 s', st.id, st.state);
    end
    pause(0.2);
  end

  s = st.summary;
  fprintf('%s: %s\n', st.id, s.name);
  for i = 1:numel(s.runs)
    if iscell(s.runs)   % runs whose fields differ decode as a cell array
      r = s.runs{i};
    else
      r = s.runs(i);
    end
    fprintf('  run %s: %d periods of %g s, ok=%d\n', r.run, r.samples, r.Ts, r.ok);
  end
  if isfield(s, 'step')
    labels = fieldnames(s.step);   % one per run label (made valid field names)
    for i = 1:numel(labels)
      f = s.step.(labels{i});
      fprintf(['  step of %.2f deg on %s: rise %.3f s, settling %.3f s, overshoot %.1f %%, ' ...
               'final error %+.4f deg, torque %.2f ... %.2f N.m\n'], ...
              f.step_deg, labels{i}, f.rise_time_s, f.settling_time_s, f.overshoot_percent, ...
              f.final_error_deg, f.torque_min, f.torque_max);
    end
  else
    fprintf('  (this experiment reports no step figures)\n');
  end

  % The first run's samples: a header of column names, one line per period.
  runs = st.runs;
  if ischar(runs)
    runs = {runs};
  end
  csv = get_text([base_url '/api/runs/' st.id '?format=csv&run=' runs{1}], token);
  nl = find(csv == char(10), 1);
  names = strsplit(strtrim(csv(1:nl - 1)), ',');
  values = sscanf(strrep(csv(nl + 1:end), ',', ' '), '%f');
  if mod(numel(values), numel(names)) ~= 0
    error('run_experiment: the CSV has %d values for %d columns', numel(values), numel(names));
  end
  data = reshape(values, numel(names), [])';
  t = data(:, strcmp(names, 't'));
  q = data(:, strcmp(names, 'true.q'));
  fprintf('  %s: %d rows x %d columns; q at t = %.3f s: %.3f deg\n', runs{1}, size(data, 1), ...
          numel(names), t(end), q(end) * 180 / pi);
end

function tf = is_octave()
  tf = exist('OCTAVE_VERSION', 'builtin') ~= 0;
end

function opts = options(token)
  args = {'Timeout', 60};
  if ~is_octave()
    args = [args, {'ContentType', 'text'}];   % the text, not a table or struct
  end
  if ~isempty(token)   % the access token, as Authorization: Bearer
    args = [args, {'HeaderFields', {'Authorization', ['Bearer ' token]}}];
  end
  opts = weboptions(args{:});
end

function txt = get_text(url, token)
  txt = webread(url, options(token));
end

function txt = post_json(url, body, token)
  if ~is_octave()
    opts = options(token);
    opts.MediaType = 'application/json';   % a char body is sent as it is
    txt = webwrite(url, body, opts);
    return;
  end
  file = [tempname() '.json'];
  fid = fopen(file, 'w');
  fwrite(fid, body);
  fclose(fid);
  auth = '';
  if ~isempty(token)
    auth = sprintf('-H "Authorization: Bearer %s" ', token);
  end
  [rc, out] = system(sprintf(['curl -sS -X POST -H "Content-Type: application/json" %s' ...
                              '--data-binary @"%s" -w "\\n%%{http_code}" "%s"'], auth, file, url));
  delete(file);
  if rc ~= 0
    error('run_experiment: POST %s: curl failed (%d): %s', url, rc, out);
  end
  out = strtrim(out);
  nl = find(out == char(10), 1, 'last');
  code = str2double(out(nl + 1:end));
  txt = out(1:nl - 1);
  if code < 200 || code >= 300
    err = jsondecode(txt);   % {"error", "field", "detail"}
    error('run_experiment: POST %s: %d %s (field %s): %s', url, code, err.error, err.field, err.detail);
  end
end
